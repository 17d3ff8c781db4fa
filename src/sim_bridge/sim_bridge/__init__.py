"""MuJoCo simulation of the thesis's experiments (table, can, cup, UR5e or Panda) and its ROS 2 nodes.

ROS-free core modules:

- :mod:`sim_bridge.robots`: arm + gripper models (``model_path``, ``ROBOTS``), shared with Pinocchio.
- :mod:`sim_bridge.scene`: the scene description (``SceneConfig``) and its MuJoCo composition.
- :mod:`sim_bridge.simulation`: ``Simulation``, joint position control, gripper, object moves.
- :mod:`sim_bridge.ik`, :mod:`sim_bridge.motion`: damped-least-squares IK, minimum-jerk motions.
- :mod:`sim_bridge.tracking`: the "fake object recognition" (noise, latency, drop-outs).
- :mod:`sim_bridge.teacher`: the scripted kinesthetic teacher that records demonstrations.
- :mod:`sim_bridge.render`: PNG frames and animated GIFs.
- :mod:`sim_bridge.conversions`: the one place that turns messages into numpy and back.

Nodes (thin adapters): :mod:`sim_bridge.sim_node`, :mod:`sim_bridge.track_object_node`.
(:mod:`sim_bridge.serialized` keeps the simulation's high-rate messages serialized, patched per sample.)

Quaternions: MuJoCo and this package's numpy API use w x y z (scalar first); ROS messages use
x y z w. Conversions are explicit (``quaternion_xyzw_from_wxyz`` and back).
"""

__all__ = ["robots", "scene", "simulation"]
