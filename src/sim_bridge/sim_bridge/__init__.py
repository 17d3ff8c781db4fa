"""MuJoCo simulation of tabletop tasks (the thesis's can and cup, bricks, a bar, an open box, a
tray; a UR5e or a Panda) and its ROS 2 nodes.

ROS-free core modules:

- :mod:`sim_bridge.robots`: arm + gripper models (``model_path``, ``ROBOTS``), shared with
  Pinocchio.
- :mod:`sim_bridge.scene`: the objects (``ObjectSpec``, ``BoxSpec``), the scene description
  (``SceneConfig``) and its MuJoCo composition.
- :mod:`sim_bridge.tasks`: the task kinds (objects, nominal scene, the teacher's script, the
  judged facts, the trials' ranges); :mod:`sim_bridge.judge` the predicates they judge with.
- :mod:`sim_bridge.simulation`: ``Simulation``, joint position control, gripper, object moves.
- :mod:`sim_bridge.motion`: minimum-jerk motions through the controller's IK
  (:class:`dmp_lfd.kinematics.ik.CartesianIK`).
- :mod:`sim_bridge.tracking`: the "fake object recognition" (noise, latency, drop-outs).
- :mod:`sim_bridge.teacher`: the scripted kinesthetic teacher that records demonstrations.
- :mod:`sim_bridge.trials`: randomised trial scenarios, run in process or through the graph
  (:mod:`sim_bridge.graph_trials`).
- :mod:`sim_bridge.render`: PNG frames and animated GIFs.

Nodes (thin adapters): :mod:`sim_bridge.sim_node`, :mod:`sim_bridge.track_object_node`.
(:mod:`sim_bridge.serialized` keeps the simulation's high-rate messages serialized, patched per
sample.)

Messages become numpy and back in :mod:`dmp_lfd.io.conversions`; the demonstration bags are
written by :class:`dmp_lfd.io.bags.DemonstrationBagWriter`.

Quaternions: MuJoCo and this package's numpy API use w x y z (scalar first); ROS messages use
x y z w. Conversions are explicit (``xyzw_from_wxyz`` and back).
"""

__all__ = ["robots", "scene", "simulation"]
