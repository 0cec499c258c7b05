# Environment acting on the model at one step (simulator, or the tank's own sensors).
# Directions are "going to" angles in the tank frame [rad], CCW from tank +x seen from above.

std_msgs/Header header         # stamp: time of the sample; frame_id: tank frame
float64 wave_elevation_m       # wave elevation at the wave probe [m]
float64 current_speed_m_s      # current speed [m/s]
float64 current_direction_rad  # direction the current goes to [rad], tank frame
float64 wind_speed_m_s         # wind speed [m/s]
float64 wind_direction_rad     # direction the wind goes to [rad], tank frame
float64 carriage_speed_m_s     # towing carriage speed along tank +x [m/s]
float64 load_ramp              # factor on the environmental loads during start-up [-], 0..1
