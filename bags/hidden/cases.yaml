# The hidden-effect cases shipped with dp-stand (issue 13): each is `./dp make-hidden` with these
# arguments, written by `./dp python bench/hidden_cases.py make` (deterministic in the seed) and
# scored by `./dp python bench/hidden_cases.py score`. Every case: stand bags of excitation runs on
# the MSV 1:36 (CFD hydrodynamics), the stand's mocap noise, stamp jitter, invalid frames and an
# unmodelled slow disturbance. The last `held_out` runs of each case are held out (not diagnosed).
# answer: what diagnose should name first -- the hidden effect, or (confounded) the class it is in.
cases:
  hull_interaction_app_b:
    # dissertation App. B: the starboard azimuth's thrust falls most at 225 deg (jet on the skeg)
    effect: hull_interaction
    thruster: Thr2
    params: {loss: 0.4, centre_deg: 225, width_deg: 25}
    pairs: [[315, 45], [135, 225], [40, 320], [90, 250], [180, 200], [45, 215]]
    runs: 12
    seed: 31
  thrust_coefficient:
    effect: thrust_coefficient
    thruster: Thr1
    params: {kappa: -0.35}
    seed: 32
  mocap_latency:
    effect: mocap_latency
    params: {delay_s: 0.3}
    seed: 33
  current:
    effect: current
    params: {x_m_s: 0.02}
    seed: 34
  heading_bias:
    effect: heading_bias
    params: {bias_deg: 4.0}
    seed: 35
  confounded_thrust_or_hull:
    # Thr1 at 315 deg in every run: a loss in a sector around 315 deg and a thrust error of Thr1
    # push the same way; only runs at other angles tell them apart
    effect: hull_interaction
    thruster: Thr1
    params: {loss: 0.4, centre_deg: 315, width_deg: 30}
    pairs: [[315, 45], [315, 0], [315, 320], [315, 45]]
    seed: 36
    answer: [thrust_coefficient:Thr1, hull_interaction:Thr1]
  clean:
    effect: none
    seed: 37
defaults:
  # the model the cases were built on: the MSV with the prototype simulator's thrust reading (the
  # cases test the diagnosis, not the thrusters; docs/thrust_model.md)
  vessel: ../../static_tool/vessels/msv_1to36_prototype.yaml
  # short, hard runs: 30 s of PRBS at up to 90 % of each drive's rpm keeps the model within about
  # 1 m of its start (the tank is 7 m wide), and lifts a small effect's signature above the
  # mocap noise's floor of the 5-s prediction error (bench/hidden_floor.py: 90 s at 60 % moved
  # it 2-3 m and left a 4 deg heading bias at a 15-25 % fall)
  runs: 10
  duration_s: 30.0
  rpm_fraction: 0.9
  held_out: 3                 # the last three runs: the refit's 5-s error is judged on them
