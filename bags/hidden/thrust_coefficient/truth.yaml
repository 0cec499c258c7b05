base: ../../../static_tool/vessels/msv_1to36_prototype.yaml
effects:
- name: thrust_coefficient
  thruster: Thr1
  kappa: -0.35
