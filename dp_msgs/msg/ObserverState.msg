# Estimates of the nonlinear passive observer with wave filter (dissertation Eqs. 5.1-5.16).

std_msgs/Header header     # stamp: time of the estimate; frame_id: tank frame
float64[3] eta_hat         # low-frequency pose (x m, y m, psi rad), tank frame
float64[3] nu_hat          # low-frequency velocity (u m/s, v m/s, r rad/s), body frame
float64[3] bias_hat        # slowly varying bias force (N, N, N m), body frame
float64[3] eta_wave_hat    # wave-frequency motion (x m, y m, psi rad), tank frame
