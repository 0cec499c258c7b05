"""A run to validate a model on: the measured run from its bag, with the model and environment it is
compared against.

A bag this project recorded carries its scenario (the MCAP metadata record ``dp_run``): its
vessel file is the model and its ``environment:`` the environment, unless the command line gives
others. A stand bag carries neither: ``--model VESSEL.yaml`` is required, ``--env ENV.yaml``
(an ``environment:`` section, :mod:`sim_plant.config`) optional (calm water without it).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sim_plant.config import environment_from_mapping, load_plant_model
from sim_plant.environment import EnvironmentSpec
from sim_plant.model import PlantModel
from sim_plant.validation.measured import MeasuredRun
from static_tool.fields import read_yaml

from ..bags.measured import read_measured_run
from ..bags.read import BagError, project_bag, scenario_of_bag
from ..config.scenario import scenario_from_mapping


@dataclass(frozen=True)
class RunCase:
    """One measured run with the model and environment to compare it with.

    ``env_offset_s``: the environment's clock at the run's t = 0 (a project bag's first stamp,
    since its scenario's load ramp starts at sim time 0; 0 for a stand bag).
    """

    run: MeasuredRun
    model: PlantModel
    environment: EnvironmentSpec
    env_offset_s: float
    model_from: str
    environment_from: str


def recorded_scenario(path: str | Path) -> dict | None:
    """The scenario in a project bag's ``dp_run`` record; None for any other bag."""
    bag = project_bag(Path(path))
    return scenario_of_bag(bag) if bag is not None else None


def read_environment(path: str | Path) -> EnvironmentSpec:
    """An environment file: the ``environment:`` mapping itself, or a file holding one under that key."""
    raw, source = read_yaml(path)
    if isinstance(raw, dict) and "environment" in raw:
        return environment_from_mapping(raw["environment"], source)
    return environment_from_mapping(raw, source)


def load_case(bag: str | Path, *, model: str | Path | None = None, env: str | Path | None = None) -> RunCase:
    """The run in ``bag`` with its model and environment (see the module docstring).

    Raises
    ------
    BagError
        The bag cannot be read or lacks what a measured run needs; a stand bag without ``model``.
    static_tool.errors.InputError
        A model or environment file that does not validate (file, field, value).
    """
    run = read_measured_run(bag)
    scenario_raw = recorded_scenario(bag)
    scenario = None
    if scenario_raw is not None and (model is None or env is None):
        scenario = scenario_from_mapping(scenario_raw, f"{run.source} (dp_run scenario)", Path.cwd())
    if model is not None:
        plant_model, model_from = load_plant_model(model), str(model)
    elif scenario is not None:
        plant_model, model_from = load_plant_model(scenario.vessel_path), f"{scenario.vessel_path} (the run's scenario)"
    else:
        raise BagError(f"{run.source}: a stand bag names no model: give --model VESSEL.yaml")
    if env is not None:
        environment, env_from, offset = read_environment(env), str(env), 0.0
    elif scenario is not None:
        environment, env_from, offset = scenario.environment, "the run's scenario", run.t0_epoch_s
    else:
        environment, env_from, offset = EnvironmentSpec(), "calm water (no --env)", 0.0
    return RunCase(run, plant_model, environment, offset, model_from, env_from)
