base: ../../../static_tool/vessels/msv_1to36_prototype.yaml
