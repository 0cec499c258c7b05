# the scenario as run: /work/main/ros_ws/build/dp_nodes/dp_nodes/config/scenarios/test21.yaml with the command line's --set and --duration applied
name: 'test 21: current 0.030 m/s, heading 90 deg'
vessel: msv_1to36_cfd
duration_s: 185
seed: 21
initial:
  x_m: 0.0
  y_m: 0.0
  heading_deg: 90
reference:
  x_m: 0.0
  y_m: 0.0
  heading_deg: 90
environment:
  carriage_speed_m_s: 0.03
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
      Thr1: 315
      Thr2: 252
evaluation:
  start_s: 20
