# One named generalised force acting on the hull (e.g. "damping", "current", "wave_drift", "wind").

string name
float64[3] tau             # (Fx N, Fy N, Mz N m), body frame
