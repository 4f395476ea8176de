# The active sequence of the shot at one control tick; plan times in seconds since the shot started.
std_msgs/Header header
string name
uint32 index
float64 t0_s
float64 t1_s
float64 plan_time_s
float64 progress
