base: ../../../static_tool/vessels/msv_1to36_prototype.yaml
effects:
- name: current
  x_m_s: 0.02
  y_m_s: 0.0
