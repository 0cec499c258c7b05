# Stand test 28 (dissertation Table 7.2): JONSWAP Hs 0.04 m, Tp 0.92 s, gamma 3.3, reference heading 90 deg,
# azimuths fixed at 40 / 320 deg (port / starboard thrust direction). Realisation 3:20 on the stand;
# measured there (Table 7.4): 0.64 m, 24.7 deg, not kept.
name: "test 28: JONSWAP Hs 0.04 m, Tp 0.92 s, gamma 3.3, heading 90 deg"
vessel: msv_1to36_cfd          # the simulator's hull (CFD-identified); msv_1to36_test for the other
duration_s: 220            # 20 s load build-up + the stand's realisation time
seed: 28
initial: {x_m: 0.0, y_m: 0.0, heading_deg: 90}
reference: {x_m: 0.0, y_m: 0.0, heading_deg: 90}
environment:
  # JONSWAP from the wavemaker at the +x end (waves come from 0 deg, travel to -x): with heading 90 deg
  # that is beam seas from starboard (alpha = 90 deg). Seeded: the same run every time.
  waves: {hs_m: 0.04, tp_s: 0.92, gamma: 3.3, direction_deg: 0.0, seed: 28}
  ramp_time_s: 20
  probe: {x_m: 0.0, y_m: 0.0}   # undisturbed elevation at the reference position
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
  fixed_angle: {angles_deg: {Thr1: 40, Thr2: 320}}
evaluation:
  start_s: 20                 # indicators over the realisation only (after the build-up)
