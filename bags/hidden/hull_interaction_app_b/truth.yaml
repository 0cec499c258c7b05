base: ../../../static_tool/vessels/msv_1to36_prototype.yaml
effects:
- name: hull_interaction
  thruster: Thr2
  loss: 0.4
  centre_deg: 225.0
  width_deg: 25.0
