# One target's centre: pose (world ENU, target frame FLU), velocity (world, m/s) and the
# position covariance (row-major 3x3, m^2; has_covariance false for ground truth).
string name
string cls
geometry_msgs/Pose pose
geometry_msgs/Vector3 velocity
float64[9] position_covariance
bool has_covariance
