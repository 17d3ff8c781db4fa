from setuptools import find_packages, setup

package_name = "sim_bridge"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="LfD maintainers",
    maintainer_email="lfd@example.com",
    description="MuJoCo simulation, nodes and scripted teacher for adaptive LfD with DMPs",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "sim_node = sim_bridge.sim_node:main",
            "track_object = sim_bridge.track_object_node:main",
            "record_demo = sim_bridge.teacher:main",
            "render_run = sim_bridge.render:main",
        ],
        # The model files of dmp_lfd's built-in robot names (dmp_lfd.kinematics.robots).
        "dmp_lfd.robot_models": ["mjcf = sim_bridge.robots:model_path"],
    },
)
