# A high-rate setpoint sent to the vehicle: camera position, velocity, orientation and lens.
# Position/velocity in the world frame (ENU, m, m/s); orientation of the camera body (FLU) in the world.
std_msgs/Header header
geometry_msgs/Point position
geometry_msgs/Vector3 velocity
geometry_msgs/Quaternion orientation
float64 focal_length_m
float64 focus_distance_m
float64 aperture_fnum
