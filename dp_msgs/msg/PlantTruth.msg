# True state of the simulated plant at one step (simulator only; never seen by the controller).

std_msgs/Header header     # stamp: sim time of the state; frame_id: tank frame
float64[3] eta             # pose (x m, y m, psi rad), tank frame
float64[3] nu              # velocity (u m/s, v m/s, r rad/s), body frame
float64[3] nu_dot          # acceleration (du m/s^2, dv m/s^2, dr rad/s^2), body frame
LoadComponent[] loads      # every generalised force term, body frame
float64[3] tau_thrusters   # sum of the thruster forces (Fx N, Fy N, Mz N m), body frame
