from setuptools import find_packages, setup

package_name = "dmp_lfd"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    # The Fast DDS loopback profile, found next to dmp_lfd/ros/ros_isolation.py.
    package_data={"dmp_lfd.ros": ["fastdds_loopback.xml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="LfD DMP maintainers",
    maintainer_email="dev@lfd-dmp.invalid",
    description="Adaptive learning from demonstration with Dynamic Movement Primitives.",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            # learning
            "learn_node = dmp_lfd.ros.learn_node:main",
            "learn_cli = dmp_lfd.learn_cli:main",
            "plot_segmentation = dmp_lfd.learn_cli:plot_main",
            # execution
            "execute_node = dmp_lfd.ros.execute_node:main",
            "cartesian_controller_node = dmp_lfd.ros.cartesian_controller_node:main",
            "lfd_pipeline = dmp_lfd.ros.pipeline:main",
        ]
    },
)
