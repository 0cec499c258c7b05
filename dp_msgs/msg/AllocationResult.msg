# One thrust allocation: demand in, per-thruster thrusts out.
# Generalised forces are (Fx [N], Fy [N], Mz [N m]) in the body frame (x forward, y port, z up).

std_msgs/Header header     # stamp: control tick time; frame_id: body frame
string method              # allocation method, e.g. "qp" or "pseudo_inverse" (stand, Eqs. 7.1-7.3)
ThrusterAllocation[] thrusters
float64[3] tau_demand      # demanded (Fx N, Fy N, Mz N m), body frame
float64[3] tau_allocated   # what the allocated thrusts produce (Fx N, Fy N, Mz N m), body frame
bool feasible              # true when the demand is met within the thrusters' limits
float64 balance_error      # size of (tau_allocated - tau_demand) relative to the demand [-] (static_tool AllocationResult)
float64 total_power_w      # sum of power_w [W]
float64 solve_time_s       # wall-clock time of the solve [s]
