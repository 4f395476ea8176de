# Every detection made at one control tick.
std_msgs/Header header
Detection[] detections
