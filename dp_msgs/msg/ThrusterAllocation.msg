# Allocation result for one thruster, body frame (x forward, y port).

string name                # thruster name as in the vessel file
float64 tx_n               # thrust component along body x [N]
float64 ty_n               # thrust component along body y [N]
float64 thrust_n           # thrust magnitude [N]
float64 azimuth_rad        # thrust direction beta = atan2(ty, tx) [rad], from +x towards +y
float64 power_w            # power needed for this thrust [W]
float64 utilisation        # thrust_n over the thrust available in this direction [-], 0..1 when feasible
