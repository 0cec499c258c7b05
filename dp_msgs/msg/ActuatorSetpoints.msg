# Setpoints for all thrusters at one control tick (controller/allocation -> actuator interface).

std_msgs/Header header     # stamp: control tick time; frame_id: body frame
ThrusterCommand[] thrusters
