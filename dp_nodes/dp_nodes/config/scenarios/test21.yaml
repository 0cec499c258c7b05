# Stand test 21 (dissertation Table 7.2): current 0.030 m/s, reference heading 90 deg,
# azimuths fixed at 315 / 252 deg (port / starboard thrust direction). Realisation 2:45 on the stand;
# measured there (Table 7.4): 0.03 m, 0.3 deg, kept.
name: "test 21: current 0.030 m/s, heading 90 deg"
vessel: msv_1to36_cfd          # the simulator's hull (CFD-identified); msv_1to36_test for the other
duration_s: 185            # 20 s load build-up + the stand's realisation time
seed: 21
initial: {x_m: 0.0, y_m: 0.0, heading_deg: 90}
reference: {x_m: 0.0, y_m: 0.0, heading_deg: 90}
environment:
  # The tank made the current by towing: the model holds a fixed position relative to the carriage,
  # which runs along tank +x at 0.030 m/s (dissertation Ch. 7). The water then passes the model
  # going to -x, i.e. it comes from +x: with heading 90 deg that is from starboard (alpha = 90 deg).
  carriage_speed_m_s: 0.030
  ramp_time_s: 20
  probe: {x_m: 0.0, y_m: 0.0}
qualisys:
  # ASSUMPTION: sub-millimetre noise as QTM's residuals on the stand suggest, 10 ms from exposure to
  # the UDP packet, one frame in a thousand without the rigid body. Not printed in the dissertation.
  position_noise_m: 0.0005
  heading_noise_deg: 0.05
  latency_s: 0.01
  dropout_probability: 0.001
observer: {}
controller: {}                 # the prototype's PID gains (dp_nodes/core/pid.py)
allocation:
  # The stand's allocation (Eqs. 7.1-7.3); --set allocation.method=qp gives the simulator's QP.
  method: fixed_angle
  fixed_angle: {angles_deg: {Thr1: 315, Thr2: 252}}
evaluation:
  start_s: 20                 # indicators over the realisation only (after the build-up)
