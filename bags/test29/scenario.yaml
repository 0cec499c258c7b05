# the scenario as run: /work/main/ros_ws/build/dp_nodes/dp_nodes/config/scenarios/test29.yaml with the command line's --set and --duration applied
name: 'test 29: JONSWAP Hs 0.04 m, Tp 0.92 s, gamma 3.3, heading 90 deg'
vessel: msv_1to36_cfd
duration_s: 220
seed: 29
initial:
  x_m: 0.0
  y_m: 0.0
  heading_deg: 90
reference:
  x_m: 0.0
  y_m: 0.0
  heading_deg: 90
environment:
  waves:
    hs_m: 0.04
    tp_s: 0.92
    gamma: 3.3
    direction_deg: 0.0
    seed: 29
  ramp_time_s: 20
  probe:
    x_m: 0.0
    y_m: 0.0
qualisys:
  position_noise_m: 0.0005
  heading_noise_deg: 0.05
  latency_s: 0.01
  dropout_probability: 0.001
observer: {}
controller: {}
allocation:
  method: fixed_angle
  fixed_angle:
    angles_deg:
      Thr1: 40
      Thr2: 320
evaluation:
  start_s: 20
