# Excitation for model validation (issue 13): a sweep of the fixed azimuth angles under DP in
# test 21's current. The azimuths carry the current's load at every angle; a skeg or slipstream
# loss (hull_interaction, thruster_interaction) changes between angles, a thrust error does not:
# this is the separating run diagnose names for those look-alikes.
name: "excitation: fixed-angle sweep, current 0.030 m/s, heading 90 deg"
vessel: msv_1to36_cfd
duration_s: 260
seed: 32
initial: {x_m: 0.0, y_m: 0.0, heading_deg: 90}
reference: {x_m: 0.0, y_m: 0.0, heading_deg: 90}
environment:
  # test 21's current (0.030 m/s from starboard, by towing): the load the pair is set against, so
  # that both azimuths carry thrust at every angle (in calm water the fixed-angle allocation
  # leaves them idle and the sweep shows nothing)
  carriage_speed_m_s: 0.030
  ramp_time_s: 20
  probe: {x_m: 0.0, y_m: 0.0}
qualisys:
  # as in tests 21-30: sub-millimetre noise, 10 ms latency, one frame in a thousand lost (an assumption)
  position_noise_m: 0.0005
  heading_noise_deg: 0.05
  latency_s: 0.01
  dropout_probability: 0.001
observer: {}
controller:
  # the prototype's gains; the anti-windup saturates at about the drives' capacity (azimuths
  # 2 x 1.24 N ahead, tunnels 3.2 + 3.1 N)
  tau_max: [2.4, 6.0, 5.0]
allocation:
  method: fixed_angle
  fixed_angle: {angles_deg: {Thr1: 315, Thr2: 252}}   # Table 7.2, tests 21-25
excitation:
  # the starboard unit through App. B's skeg-loss sector (225 deg), then both turned; station
  # keeping at each pair, without reference moves: pairs far from the stand's (40/320, the mirror
  # 108/45, 0/180) lose the heading with the lumped tunnels (measured in calm water)
  azimuth_schedule:
    - {t_s: 80, angles_deg: {Thr1: 315, Thr2: 237}}
    - {t_s: 140, angles_deg: {Thr1: 315, Thr2: 225}}
    - {t_s: 200, angles_deg: {Thr1: 330, Thr2: 265}}
evaluation:
  # not a station-keeping test
  radius_limit_m: 0.5
  heading_limit_deg: 20
