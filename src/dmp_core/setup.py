from setuptools import find_packages, setup

package_name = "dmp_core"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools", "numpy", "scipy"],
    extras_require={"fast": ["numba"]},
    zip_safe=True,
    maintainer="dmp_core maintainers",
    maintainer_email="dev@example.com",
    description="ROS-free Dynamic Movement Primitives (positional and Cartesian).",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={"console_scripts": []},
)
