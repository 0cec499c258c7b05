# Setpoint for one thruster drive.

string name                # thruster name as in the vessel file (e.g. "Thr1")
float64 rpm                # propeller shaft speed setpoint [rpm]; negative = reverse where the thruster allows it
float64 azimuth_rad        # thrust direction beta [rad], from body +x towards +y (port); ignored by fixed thrusters
