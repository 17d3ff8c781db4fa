"""dmp_lfd: adaptive learning from demonstration with Dynamic Movement Primitives (Glatz 2012).

Learning half (ROS-free core, thin node):

- :mod:`dmp_lfd.learning.task_learning` -- ``learn_task(demonstration) -> LearningResult``: the
  whole pipeline (forward kinematics, segmentation at task-critical events, one Cartesian DMP per
  segment).
- :mod:`dmp_lfd.learning.segmentation` -- the steps of thesis section 3.3 (gripper, rotation and
  proximity events, object bookkeeping, reference objects); :mod:`dmp_lfd.learning.clustering` --
  O(n) single linkage.
- :mod:`dmp_lfd.learning.parameters` -- thesis Table 4.1 with units, ranges and defaults.
- :mod:`dmp_lfd.kinematics.robot_model` -- ``RobotModel`` on Pinocchio (URDF/MJCF), vectorised FK.
- :mod:`dmp_lfd.learning.demonstration`, :mod:`dmp_lfd.errors` -- inputs, validation, error codes.
- :mod:`dmp_lfd.io.conversions` -- the only place messages become numpy (xyzw <-> wxyz).
- :mod:`dmp_lfd.io.bags` -- rosbag2 bags via rosbags: demonstrations in, task bags out.
- :mod:`dmp_lfd.learning.figures` -- the thesis's segmentation figures as PNG.
- :mod:`dmp_lfd.ros.learn_node` (``learn_node``), :mod:`dmp_lfd.learn_cli` (``learn_cli``,
  ``plot_segmentation``).

Quaternions are wxyz everywhere in the core; messages are xyzw. Importing this package imports
nothing heavy: import the submodules you need.
"""

__version__ = "0.1.0"
