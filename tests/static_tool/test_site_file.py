"""The Level 2-site file reader (static_tool.environment.load_site) in process: the shipped site
files read as written (checked against an independent YAML parse), the defaults, the full-scale
environment a site gives, and every refusal naming the file, the field and the value."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from static_tool.environment import Site, load_site
from static_tool.errors import InputError

SITES = Path(__file__).resolve().parents[2] / "static_tool" / "sites"


@pytest.mark.parametrize("path", sorted(SITES.glob("*.yaml")), ids=lambda p: p.stem)
def test_each_shipped_site_reads_as_written(path: Path) -> None:
    raw = yaml.safe_load(path.read_text())
    site = load_site(path)
    assert site.name == raw["name"] and site.source == str(path)
    for key in ("wind_speed_m_s", "hs_m", "tp_s", "current_m_s"):
        assert getattr(site, key) == float(raw[key]), key
    assert site.directions_deg == tuple(float(d) for d in raw.get("directions_deg", range(0, 360, 10)))
    for key in ("wind_offset_deg", "current_offset_deg", "waves_offset_deg"):
        assert getattr(site, key) == float(raw.get(key, 0.0)), key


def _write(tmp_path: Path, text: str, name: str = "site.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_defaults_name_directions_and_offsets(tmp_path: Path) -> None:
    site = load_site(_write(tmp_path, "wind_speed_m_s: 10\nhs_m: 0\ncurrent_m_s: 0.5\n", "calm_bay.yaml"))
    assert site.name == "calm_bay"
    assert site.tp_s == 0.0 and site.hs_m == 0.0
    assert site.directions_deg == tuple(float(d) for d in range(0, 360, 10))
    assert (site.wind_offset_deg, site.current_offset_deg, site.waves_offset_deg) == (0.0, 0.0, 0.0)
    given = load_site(_write(tmp_path, "name: x\nwind_speed_m_s: 1\nhs_m: 1\ntp_s: 6\ncurrent_m_s: 0\n"
                                       "directions_deg: [0, 45.5]\nwind_offset_deg: 10\ncurrent_offset_deg: -20\n"
                                       "waves_offset_deg: 30\nnotes: anything\n"))
    assert given.directions_deg == (0.0, 45.5)
    assert (given.wind_offset_deg, given.current_offset_deg, given.waves_offset_deg) == (10.0, -20.0, 30.0)


def test_a_site_at_model_scale_gives_the_froude_scaled_full_scale_environment() -> None:
    """Speeds × √λ and Hs × λ, both times the factor; Tp × √λ only; offsets in radians."""
    site = Site("s", 2.0, 0.04, 1.6, 0.03, (90.0,), wind_offset_deg=30.0, current_offset_deg=-45.0, waves_offset_deg=90.0)
    env = site.environment(36.0, factor=1.5)
    assert env.wind_speed_m_s == pytest.approx(2.0 * 6.0 * 1.5)
    assert env.hs_m == pytest.approx(0.04 * 36.0 * 1.5)
    assert env.tp_s == pytest.approx(1.6 * 6.0)
    assert env.current_m_s == pytest.approx(0.03 * 6.0 * 1.5)
    assert (env.wind_offset_rad, env.current_offset_rad, env.waves_offset_rad) == pytest.approx(
        (math.pi / 6, -math.pi / 4, math.pi / 2))
    assert site.environment(1.0).wind_speed_m_s == 2.0  # factor 1 by default


@pytest.mark.parametrize("text, field, value", [
    ("wind_speed_m_s: 1\nhs_m: 0\ncurrent_m_s: 0\ncolour: red\n", "colour", "'red'"),
    ("wind_speed_m_s: 1\nhs_m: 2\ncurrent_m_s: 0\n", "tp_s", "'<missing>'"),
    ("wind_speed_m_s: 1\nhs_m: 2\ntp_s: 0\ncurrent_m_s: 0\n", "tp_s", "0"),
    ("wind_speed_m_s: -1\nhs_m: 0\ncurrent_m_s: 0\n", "wind_speed_m_s", "-1.0"),
    ("wind_speed_m_s: 1\nhs_m: -0.5\ncurrent_m_s: 0\n", "hs_m", "-0.5"),
    ("wind_speed_m_s: 1\nhs_m: 0\ncurrent_m_s: -0.1\n", "current_m_s", "-0.1"),
    ("wind_speed_m_s: 1\nhs_m: 0\n", "current_m_s", "'<missing>'"),
    ("hs_m: 0\ncurrent_m_s: 0\n", "wind_speed_m_s", "'<missing>'"),
    ("wind_speed_m_s: 1\ncurrent_m_s: 0\n", "hs_m", "'<missing>'"),
    ("wind_speed_m_s: 1\nhs_m: 0\ncurrent_m_s: 0\ndirections_deg: [0, 360]\n", "directions_deg", "[0, 360]"),
    ("wind_speed_m_s: 1\nhs_m: 0\ncurrent_m_s: 0\ndirections_deg: [-10]\n", "directions_deg", "[-10]"),
    ("wind_speed_m_s: 1\nhs_m: 0\ncurrent_m_s: 0\ndirections_deg: []\n", "directions_deg", "[]"),
    ("wind_speed_m_s: 1\nhs_m: 0\ncurrent_m_s: 0\ndirections_deg: [true]\n", "directions_deg", "[True]"),
    ("wind_speed_m_s: 1\nhs_m: 0\ncurrent_m_s: 0\ndirections_deg: 90\n", "directions_deg", "90"),
    ("wind_speed_m_s: 1\nhs_m: 0\ncurrent_m_s: 0\nwind_offset_deg: east\n", "wind_offset_deg", "'east'"),
    ("- a list\n", "<top>", "['a list']"),
])
def test_a_bad_site_file_is_refused_naming_file_field_and_value(tmp_path: Path, text: str, field: str, value: str) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(InputError) as err:
        load_site(path)
    assert err.value.source == str(path) and err.value.field == field
    assert str(err.value).startswith(f"{path}: {field} = {value}: "), str(err.value)
