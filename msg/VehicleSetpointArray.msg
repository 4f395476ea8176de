# The setpoints sent between one control tick and the next.
std_msgs/Header header
VehicleSetpoint[] setpoints
