"""Shared fixtures: paths of the shipped simulator vessel files and the models, loaded once."""

from __future__ import annotations

from pathlib import Path

import pytest

from sim_plant.config import load_plant_model
from sim_plant.model import PlantModel

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cfd_path() -> Path:
    return ROOT / "static_tool" / "vessels" / "msv_1to36_cfd.yaml"


@pytest.fixture(scope="session")
def test_path() -> Path:
    return ROOT / "static_tool" / "vessels" / "msv_1to36_test.yaml"


@pytest.fixture(scope="session")
def aqwa_path() -> Path:
    return ROOT / "sim_plant" / "data" / "msv_aqwa" / "ANALYSIS.LIS.gz"


@pytest.fixture(scope="session")
def cfd_model(cfd_path: Path) -> PlantModel:
    return load_plant_model(cfd_path)


@pytest.fixture(scope="session")
def test_model(test_path: Path) -> PlantModel:
    return load_plant_model(test_path)
