base: ../../../static_tool/vessels/msv_1to36_prototype.yaml
effects:
- name: heading_bias
  bias_deg: 4.0
