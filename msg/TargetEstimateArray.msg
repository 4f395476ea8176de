# Every target at one instant (estimates or ground truth), header.frame_id = world.
std_msgs/Header header
TargetEstimate[] targets
# Names of the targets whose track is lost (the loop holds while any is).
string[] lost
