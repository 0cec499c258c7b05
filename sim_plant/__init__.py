"""sim_plant: the 3-DOF vessel simulator of the DP test stand (pure numpy/scipy, no ROS).

Dissertation Ch. 3 (Fossen 2021): hull Eq. (3.1) with the utility model (3.7)–(3.8) as default,
current through the relative velocity, JONSWAP waves with first-order RAO forces and mean +
slowly varying drift (Newman) from an Aqwa listing or a parametric fallback, wind from
coefficient tables, a load ramp, and rate-limited thrusters T = a·n|n|. Typical use::

    from sim_plant.config import environment_from_mapping, load_plant_model
    from sim_plant.simulator import Plant

    model = load_plant_model("static_tool/vessels/msv_1to36_cfd.yaml")
    env = environment_from_mapping({"waves": {"hs_m": 0.04, "tp_s": 0.92, "direction_deg": 0}}, "<demo>")
    plant = Plant(model, env, dt_s=0.05, eta0=(0.0, 0.0, 1.5708))
    out = plant.step(rpm=[600, 600, 0, 0], azimuth_rad=[0.0, 0.0, 0.0, 0.0])

Frames: tank x, y, z up, ψ counter-clockwise from tank +x; body x forward, y port, z up,
origin at Lpp/2 on the centreline; thrust direction β from +x towards +y. SI inside.
"""

from .config import environment_from_mapping, load_plant_model, plant_model_from_vessel
from .environment import CurrentSpec, EnvironmentSpec, WaveSpec, WindSpec
from .model import EFFECTS, PlantModel
from .simulator import Plant, PlantOutput, PlantState
from .thrusters import rpm_for_thrust, thrust_from_rpm

__all__ = [
    "EFFECTS", "CurrentSpec", "EnvironmentSpec", "Plant", "PlantModel", "PlantOutput", "PlantState", "WaveSpec",
    "WindSpec", "environment_from_mapping", "load_plant_model", "plant_model_from_vessel", "rpm_for_thrust",
    "thrust_from_rpm",
]
