base: ../../../static_tool/vessels/msv_1to36_prototype.yaml
effects:
- name: mocap_latency
  delay_s: 0.3
