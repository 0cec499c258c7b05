# DP supervisor state: mode, alarms and position-keeping statistics against the run's limits.

uint8 MODE_OFF=0
uint8 MODE_DP=1
uint8 MODE_MANUAL=2
uint8 MODE_EMERGENCY_STOP=3

std_msgs/Header header
uint8 mode                     # one of MODE_*
string[] alarms                # active alarms, short identifiers
float64[3] eta_reference       # reference pose (x m, y m, psi rad), tank frame
float64 radius_m               # horizontal distance of the pose from the reference [m]
float64 radius_max_m           # allowed radius [m]
float64 heading_error_rad      # psi - psi_reference wrapped to (-pi, pi] [rad]
float64 heading_error_max_rad  # allowed |heading error| [rad]
float64 rms_radius_m           # RMS of radius_m since the run started [m]
float64 rms_heading_error_rad  # RMS of heading_error_rad since the run started [rad]
float64 elapsed_s              # time in DP since the run started [s]
bool within_limits             # radius_m <= radius_max_m and |heading_error_rad| <= heading_error_max_rad
