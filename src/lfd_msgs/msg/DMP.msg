# One learned Cartesian Dynamic Movement Primitive: 3 position systems and 1 unit-quaternion orientation
# system sharing one canonical phase (thesis chapter 2; orientation after Ude et al. 2014).
# Holds everything needed to run it with no other state. Poses are in the task frame (see DMPLfDTask).

uint8 FORMULATION_ORIGINAL = 0   # Ijspeert 2003, thesis eq. 2.1: forcing term scaled by (g - x0)
uint8 FORMULATION_MODIFIED = 1   # Hoffmann/Pastor 2009, thesis eq. 2.5
uint8 formulation

float64 k                     # spring constant K [1/s^2] of every transformation system
float64 d                     # damping D [1/s] (critically damped: D = 2 sqrt(K))
float64 alpha_s               # canonical system decay alpha (thesis eq. 2.2), dimensionless
float64 duration              # demonstrated duration tau [s]; execution may scale it
float64 goal_filter_alpha     # goal filter gain [1/s]; 0 = the goal jumps when changed
float64 phase_stop_alpha      # phase stopping gain alpha_e [1/m^2]; 0 = no phase stopping

float64[] centers             # basis function centres c_i in phase s, length n_basis
float64[] widths              # basis function widths h_i, length n_basis
# Forcing-term weights, row-major (6, n_basis): rows x, y, z, then the 3 rotation-vector components.
float64[] weights

geometry_msgs/Pose start      # demonstrated start pose (position [m], orientation xyzw)
geometry_msgs/Pose goal       # demonstrated goal pose
geometry_msgs/Twist start_velocity  # demonstrated start velocity: linear [m/s], angular [rad/s], task frame
