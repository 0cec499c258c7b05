"""``./dp run`` and ``./dp replay`` with ``--set``: a relative vessel path typed on the command line
is the user's (relative to where they typed it, not to --out), and OUT/scenario.yaml is the
scenario as run, --set values applied, that loads again to the same scenario."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

from dp_nodes.config.scenario import load_scenario
from static_tool.fields import parse_yaml
from static_tool.vessel import builtin_vessel_path

pytestmark = pytest.mark.slow
REPO = Path(__file__).resolve().parents[2]
RECORDED = REPO / "bags" / "test21"
SETS = ("--set", "vessel=vessels/v.yaml", "--set", "evaluation.radius_limit_m=0.3", "--set", "allocation.method=qp")


def _work_dir(tmp_path: Path) -> tuple[Path, Path]:
    """A working directory holding vessels/v.yaml: the shipped CFD-hull model under another name."""
    shipped = builtin_vessel_path("msv_1to36").parent
    text = (shipped / "msv_1to36_cfd.yaml").read_text(encoding="utf-8")
    for rel in ("msv_1to36.yaml", "../../sim_plant/data/msv_aqwa/ANALYSIS.LIS.gz"):
        text = text.replace(f": {rel}\n", f": {(shipped / rel).resolve()}\n")
    text = text.replace("\nname: ", "\nname: copy of the CFD hull\n# was: ", 1)
    work = tmp_path / "work"
    (work / "vessels").mkdir(parents=True)
    (work / "vessels" / "v.yaml").write_text(text, encoding="utf-8")
    return work, (work / "vessels" / "v.yaml").resolve()


def _runner(work: Path, env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dp_nodes.launch.runner", *args], capture_output=True, text=True,
                          env=env, timeout=600, cwd=work)


def _check_scenario_as_run(out: Path, vessel: Path, duration_s: float) -> None:
    written = parse_yaml((out / "scenario.yaml").read_text(encoding="utf-8"))
    assert written["vessel"] == str(vessel)
    assert written["evaluation"]["radius_limit_m"] == 0.3 and written["allocation"]["method"] == "qp"
    assert written["duration_s"] == duration_s
    again = load_scenario(out / "scenario.yaml")  # from here, not from the working directory of the run
    assert again.raw == written and again.vessel.name == "copy of the CFD hull"
    assert again.evaluation.radius_limit_m == 0.3 and again.allocation.method == "qp"
    # the run used it: its limits in the summary, the same scenario in the bag's dp_run record
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["limits"]["radius_m"] == 0.3
    with open(out / "bag" / "bag_0.mcap", "rb") as f:
        (record,) = [m for m in make_reader(f).iter_metadata() if m.name == "dp_run"]
    assert json.loads(record.metadata["scenario_yaml"]) == written
    assert record.metadata["vessel_file"] == str(vessel)


def test_run_with_a_relative_vessel_on_the_command_line(tmp_path, graph_env):
    work, vessel = _work_dir(tmp_path)
    out = tmp_path / "run"
    proc = _runner(work, graph_env, "test21", "--duration", "2", *SETS, "--out", str(out))
    assert proc.returncode in (0, 1), proc.stderr
    _check_scenario_as_run(out, vessel, 2.0)


def test_replay_with_a_relative_vessel_on_the_command_line(tmp_path, graph_env):
    work, vessel = _work_dir(tmp_path)
    out = tmp_path / "replay"
    proc = _runner(work, graph_env, "--replay", str(RECORDED), "--duration", "2", *SETS, "--out", str(out))
    assert proc.returncode in (0, 1), proc.stderr
    _check_scenario_as_run(out, vessel, 2.0)
