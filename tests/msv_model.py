"""The 1:36 MSV's M = M_RB + M_A and linear damping D, read from the simulator's vessel file
(``msv_1to36_cfd.yaml``) through sim_plant, as the scenario gives them to the observer."""

from sim_plant.config import load_plant_model
from static_tool.vessel import builtin_vessel_path

MSV_CFD_PATH = builtin_vessel_path("msv_1to36").with_name("msv_1to36_cfd.yaml")
#: The same vessel with the prototype simulator's thrust reading, the model-validation benchmark's
#: (bags/hidden/cases.yaml, docs/thrust_model.md): the diagnose tests' thresholds were set on it.
MSV_PROTOTYPE_PATH = MSV_CFD_PATH.with_name("msv_1to36_prototype.yaml")
_MODEL = load_plant_model(MSV_CFD_PATH)
MSV_MASS = _MODEL.mass_matrix
MSV_DAMPING = _MODEL.damping.linear_matrix()
