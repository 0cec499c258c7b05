base: ../../../static_tool/vessels/msv_1to36_prototype.yaml
effects:
- name: hull_interaction
  thruster: Thr1
  loss: 0.4
  centre_deg: 315.0
  width_deg: 30.0
