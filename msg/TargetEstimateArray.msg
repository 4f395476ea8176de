# Every target at one instant (estimates or ground truth), header.frame_id = world.
std_msgs/Header header
TargetEstimate[] targets
