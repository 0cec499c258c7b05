"""The command line, run as a separate process exactly as a user runs it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "static_tool", *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)


@pytest.fixture(scope="module")
def rv_out(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("rv")
    p = run("capability", "static_tool/vessels/rescue_vessel.yaml", "--level", "1", "--failure", "worst", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "DP capability-L1(" in p.stdout
    return out


def test_capability_writes_every_output(rv_out: Path) -> None:
    """JSON, CSV, PNG+SVG polars and a one-page PDF are written."""
    for name in ("capability.json", "capability.csv", "allocation.csv", "report.pdf",
                 "capability_dp.png", "capability_dp.svg", "capability_wind.png", "capability_wind.svg",
                 "power.png", "power.svg"):
        assert (rv_out / name).stat().st_size > 0, name
    assert (rv_out / "report.pdf").read_bytes().startswith(b"%PDF")
    assert (rv_out / "report.pdf").read_bytes().count(b"/Type /Page\n") + \
        (rv_out / "report.pdf").read_bytes().count(b"/Type /Page ") <= 2


def test_capability_json_schema(rv_out: Path) -> None:
    """cases → intact and worst → directions, DP number, fraction and per-direction allocation."""
    data = json.loads((rv_out / "capability.json").read_text())
    assert set(data["cases"]) == {"intact", "worst"}
    for case in data["cases"].values():
        assert case["directions_deg"] == [float(d) for d in range(0, 360, 10)]
        assert len(case["dp_number"]) == len(case["fraction"]) == len(case["allocation"]) == 36
        assert all(0 <= k <= 11 for k in case["dp_number"])
        first = case["allocation"][0]["allocation"]
        assert {"tx_n", "ty_n", "thrust_n", "angle_deg", "utilisation", "power_kw"} <= set(first["thrusters"][0])
        assert {"total_power_kw", "balance_residual_fx_fy_mz", "feasible"} <= set(first)
    assert data["notation"].startswith("DP capability-L1(")


def test_csv_matches_json(rv_out: Path) -> None:
    """capability.csv carries the same DP numbers as the JSON."""
    data = json.loads((rv_out / "capability.json").read_text())
    rows = (rv_out / "capability.csv").read_text().splitlines()[1:]
    intact = [int(r.split(",")[2]) for r in rows if r.startswith("intact,")]
    assert intact == data["cases"]["intact"]["dp_number"]


def test_allocate_json_and_exit_codes() -> None:
    """allocate: 0 and a balanced JSON allocation when feasible, 1 when infeasible."""
    p = run("allocate", "rescue_vessel", "--force", "1e5", "-2e5", "-1e6", "--json")
    assert p.returncode == 0, p.stderr
    a = json.loads(p.stdout)
    assert a["feasible"]
    fx = sum(t["tx_n"] for t in a["thrusters"])
    assert abs(fx - 1e5) < 1e-6 * 1e5
    assert run("allocate", "rescue_vessel", "--force", "1e8", "0", "0").returncode == 1


@pytest.mark.parametrize("args, expect", [
    (("capability", "no/such/vessel.yaml"), "no/such/vessel.yaml"),
    (("capability", "rescue_vessel", "--level", "2-site"), "--site"),
    (("capability", "rescue_vessel", "--level", "5"), "invalid choice"),
    (("allocate", "rescue_vessel", "--force", "1", "2"), "--force"),
    (("capability", "rescue_vessel", "--failure", "Thr9"), "Thr9"),
    (("capability", "rescue_vessel", "--jobs", "0"), "--jobs"),
])
def test_bad_input_exits_2_with_one_line_reason(args: tuple[str, ...], expect: str) -> None:
    """Bad input: exit code 2 and a single stderr line that names what is wrong."""
    p = run(*args)
    assert p.returncode == 2
    lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith("usage")]
    assert len(lines) == 1, p.stderr
    assert expect in lines[0]


def test_malformed_vessel_field_is_named(tmp_path: Path) -> None:
    """A negative diameter in a vessel file: exit 2 naming the file, the field and the value."""
    src = (ROOT / "static_tool/vessels/msv.yaml").read_text().replace("diameter_m: 2.880", "diameter_m: -2.880", 1)
    bad = tmp_path / "bad.yaml"
    bad.write_text(src)
    p = run("capability", str(bad))
    assert p.returncode == 2
    assert str(bad) in p.stderr and "thrusters[0].diameter_m" in p.stderr and "-2.88" in p.stderr


def test_help_exits_0() -> None:
    for cmd in ((), ("capability",), ("allocate",)):
        assert run(*cmd, "--help").returncode == 0


def test_what_if_switches_on_the_command_line(tmp_path: Path) -> None:
    """--no-flushing … --no-skeg-loss reach the capability: the JSON lists what is off, the summary
    says it is a what-if, and the RV's DP numbers cannot fall (losses only ever remove thrust)."""
    base, what_if = tmp_path / "base", tmp_path / "what_if"
    assert run("capability", "rescue_vessel", "--no-plots", "--out", str(base)).returncode == 0
    p = run("capability", "rescue_vessel", "--no-plots", "--out", str(what_if), "--no-flushing", "--no-dead-flushing",
            "--no-ventilation", "--no-skeg-loss")
    assert p.returncode == 0, p.stderr
    assert "what-if: switched off flushing, dead_flushing, ventilation, skeg_loss" in p.stdout
    a = json.loads((base / "capability.json").read_text())
    b = json.loads((what_if / "capability.json").read_text())
    assert a["interactions_off"] == [] and b["interactions_off"] == ["flushing", "dead_flushing", "ventilation",
                                                                     "skeg_loss"]
    fa, fb = a["cases"]["intact"]["fraction"], b["cases"]["intact"]["fraction"]
    assert all(y >= x for x, y in zip(fa, fb)) and any(y > x for x, y in zip(fa, fb))
    assert run("allocate", "rescue_vessel", "--force", "1e5", "0", "0", "--no-flushing").returncode == 0
    assert run("allocate", "rescue_vessel", "--force", "1e5", "0", "0", "--no-ventilation").returncode == 2
