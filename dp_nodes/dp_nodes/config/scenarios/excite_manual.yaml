# Excitation for model validation (issue 13): a manual thrust sequence in calm water. DP holds the
# vessel between segments; in each 2-3 s segment DP is off and the units give a set thrust: surge
# ahead and astern on the azimuths, sway and yaw on the tunnels, sway on the azimuths. Open-loop
# steps: the controller does not smooth them away, so the thrust model and the added mass show
# cleanly (the stand's operator panel in manual mode does the same).
name: "excitation: manual thrust sequence, calm water, heading 90 deg"
vessel: msv_1to36_cfd
duration_s: 220
seed: 33
initial: {x_m: 0.0, y_m: 0.0, heading_deg: 90}
reference: {x_m: 0.0, y_m: 0.0, heading_deg: 90}
environment: {}
qualisys:
  # as in tests 21-30: sub-millimetre noise, 10 ms latency, one frame in a thousand lost (an assumption)
  position_noise_m: 0.0005
  heading_noise_deg: 0.05
  latency_s: 0.01
  dropout_probability: 0.001
observer: {}
controller:
  # the prototype's gains but 200 N s/m of surge damping (ratio about 0.7 instead of 0.25): with
  # the prototype's 70, the return from a 0.3 N, 2 s push saturates the azimuths and limit-cycles,
  # growing (measured); the reference moves at 10 mm/s and 0.5 deg/s, the anti-windup saturates
  # at about the drives' capacity
  kd: [200, 100, 100]
  reference_rate_m_s: 0.01
  reference_rate_deg_s: 0.5
  tau_max: [2.4, 6.0, 5.0]
allocation:
  method: qp                  # DP between the segments (the QP turns the azimuths ahead or astern)
excitation:
  # short pushes: a longer or harder one leaves the vessel 0.1 m off in surge, from where the
  # prototype PID limit-cycles (the azimuths turning astern and back; measured)
  manual_thrust:
    - {t_s: 20, duration_s: 2, thrust_n: {Thr1: 0.3, Thr2: 0.3}, azimuth_deg: {Thr1: 0, Thr2: 0}}
    - {t_s: 60, duration_s: 2, thrust_n: {Thr1: 0.3, Thr2: 0.3}, azimuth_deg: {Thr1: 180, Thr2: 180}}
    - {t_s: 100, duration_s: 3, thrust_n: {Thr3: 0.3, Thr4: 0.3}}
    - {t_s: 140, duration_s: 3, thrust_n: {Thr3: 0.25, Thr4: -0.25}}
    - {t_s: 180, duration_s: 2, thrust_n: {Thr1: 0.3, Thr2: 0.3}, azimuth_deg: {Thr1: 70, Thr2: 70}}
evaluation:
  radius_limit_m: 0.5
  heading_limit_deg: 20
