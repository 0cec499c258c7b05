# Measured state of all thrusters (actuator interface / plant -> controller, recorder, panel).

std_msgs/Header header     # stamp: time of the measurement; frame_id: body frame
ThrusterFeedback[] thrusters
