# Excitation for model validation (issue 13): reference steps, then a reference PRBS, under DP in
# calm water. Station keeping barely moves the hull; steps of 0.1 m and 10 deg make the sway
# and yaw damping and added mass show, the PRBS spreads the excitation over frequency. An
# operator repeats it on the stand with the reference service at the same times.
name: "excitation: reference steps and PRBS, calm water, heading 90 deg"
vessel: msv_1to36_cfd
duration_s: 340
seed: 31
initial: {x_m: 0.0, y_m: 0.0, heading_deg: 90}
reference: {x_m: 0.0, y_m: 0.0, heading_deg: 90}
environment: {}               # the tank at rest
qualisys:
  # as in tests 21-30: sub-millimetre noise, 10 ms latency, one frame in a thousand lost (an assumption)
  position_noise_m: 0.0005
  heading_noise_deg: 0.05
  latency_s: 0.01
  dropout_probability: 0.001
observer: {}
controller:
  # the prototype's gains; the reference moves at 10 mm/s and 0.5 deg/s towards a step (a DP
  # reference model), and the anti-windup saturates at about the drives' capacity (azimuths
  # 2 x 1.24 N ahead, tunnels 3.2 + 3.1 N): without them a step drives the PID into saturation
  # and a growing oscillation (measured on these scenarios)
  reference_rate_m_s: 0.01
  reference_rate_deg_s: 0.5
  tau_max: [2.4, 6.0, 5.0]
allocation:
  # the simulator's QP (it turns the azimuths): the stand's fixed pair 315/252 deg cannot follow a
  # sway step (the vessel loses its heading, measured); run excite_sweep for fixed angles
  method: qp
excitation:
  # along the tank (sway at heading 90 deg) and in heading; no surge step: back from one needs
  # the azimuths to turn astern, which makes the prototype PID limit-cycle (excite_manual pushes
  # the surge open-loop instead)
  reference_steps:
    - {t_s: 20, x_m: 0.10}
    - {t_s: 60, x_m: 0.0}
    - {t_s: 100, heading_deg: 100}
    - {t_s: 140, heading_deg: 90}
    - {t_s: 180, x_m: -0.10}
    - {t_s: 220, x_m: 0.0}
  reference_prbs: {start_s: 250, end_s: 330, bit_s: 10, x_m: 0.04, heading_deg: 3}
evaluation:
  # not a station-keeping test: limits wide enough for the steps
  radius_limit_m: 0.5
  heading_limit_deg: 20
