# Parameters of the segmentation that produced a task (thesis Table 4.1). Durations in seconds, so any
# sampling rate works (the thesis assumed 1 kHz).

float64 min_segment_duration                 # [s] minimum duration of one DMP segment (thesis 1.0)
float64 gripper_change_threshold             # [m/s] gripper-width velocity noise band (thesis 5e-5 m a 1 ms sample = 0.05 m/s)
float64 gripper_change_min_duration          # [s] minimum duration of a gripper event (thesis 1.0)
float64 gripper_change_distance_duration     # [s] minimum time between two gripper events (thesis 1.5)
float64 roll_angle_change_threshold          # [rad/s] roll velocity noise band (thesis 2e-4 rad a 1 ms sample = 0.2 rad/s)
float64 roll_angle_change_min_duration       # [s] minimum duration of a rotation event (thesis 1.0)
float64 roll_angle_change_distance_duration  # [s] minimum time between two rotation events (thesis 1.0)
float64 object_distance_threshold            # [m] max end-effector/object distance of a proximity candidate (0.13)
float64 smoothing_sigma                      # [s] standard deviation of the Gaussian smoothing
uint8 roll_axis                              # end-effector axis whose rotation is the roll: 0 = x, 1 = y, 2 = z
bool put_back_reference                      # a release may refer to the place the released object was grasped from (false: thesis rule)
float64 put_back_radius                      # [m] a release this close to that place puts the object back
bool rotation_end_events                     # a roll rotation also ends a segment where it stops (false: thesis rule)
