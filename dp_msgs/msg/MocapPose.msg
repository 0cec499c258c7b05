# One motion-capture (Qualisys) frame of the model's rigid body.
# Pose of the body frame (x forward, y port, z up, origin at Lpp/2 on the centreline at the base line)
# in the tank/carriage frame (x along the tank, y to port of the carriage, z up); angles in radians,
# yaw counter-clockwise from above.

std_msgs/Header header     # stamp: sim/ROS time the frame was received; frame_id: the tank/carriage frame
uint32 frame_number        # camera system frame counter (wraps; gaps mean dropped frames)
float64 camera_time_s      # camera system timestamp [s], its own clock

float64 x_m                # [m]
float64 y_m                # [m]
float64 z_m                # [m]
float64 roll_rad           # [rad] about body x
float64 pitch_rad          # [rad] about body y
float64 yaw_rad            # [rad] heading psi, CCW from tank +x seen from above

float64 residual_m         # mean marker fit residual [m]
bool valid                 # false when the body was not tracked in this frame (pose fields then meaningless)
