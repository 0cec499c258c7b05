"""The operator panel in a real headless browser (Playwright driving the system's Chromium) against
the emulated stand: each control changes what it should, seen on the page and, after the run, in
the bag (the drives' feedback is what the emulated ACS's registers say they do)."""

from __future__ import annotations

import json
import math
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, bag_messages, listening_on, panel_url, runner_env, stop_runner, wait_for_line
from mcap.reader import make_reader

from dp_nodes.config.scenario import load_scenario
from dp_nodes.loop.runners import ControllerRunner

pytestmark = pytest.mark.slow

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
# as the machine's notes say: headless, and nothing that would reach beyond the machine
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
WAIT_MS = 20_000


def _stamp(m) -> int:
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


def test_every_panel_control_acts_on_the_emulated_stand(tmp_path):
    from playwright.sync_api import expect, sync_playwright

    expect.set_options(timeout=WAIT_MS)

    assert Path(CHROMIUM).exists(), f"{CHROMIUM} missing: ./dp setup installs Debian's chromium for this test"
    out = tmp_path / "run"
    runner = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--profile", "stand-emulated",
                               "--duration", "400", "--panel", "--set", "qualisys.outages_s=[[15.0, 30.0]]",
                               "--out", str(out), "--no-cpu-latency-request"],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=runner_env(), cwd=REPO)
    try:
        wait_for_line(out / "logs" / "qualisys.log", "streaming", runner, 120.0)
        url = panel_url(out / "logs" / "panel.log")
        assert url.startswith("http://127.0.0.1:")
        pids = json.loads((out / "pids.json").read_text())
        served = listening_on(pids["panel"])  # the panel's HTTP server, on loopback only
        assert served and all(a.startswith("0100007F:") for a in served), served
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page()
            page.set_default_timeout(WAIT_MS)
            page.goto(url)
            answer = page.locator("#answer")

            # live values: the pose, the camera's frame counter moving, the mocap statistics
            expect(page.locator("#mode")).to_have_text("dp")
            expect(page.locator("#pose-x")).not_to_have_text("—")
            frame = int(page.locator("#mocap-frame").inner_text())
            page.wait_for_function(f"+document.getElementById('mocap-frame').textContent > {frame}")
            assert float(page.locator("#mocap-rate").inner_text()) > 0.0

            # gains: applied as the controller's parameters and read back; a negative one refused
            page.fill("#kp-0", "120")
            page.click("#btn-gains-set")
            expect(answer).to_contain_text("✓ gains")
            expect(page.locator("#gains-now")).to_contain_text("kp [120, 80, 80]")
            page.fill("#kd-1", "-1")
            page.click("#btn-gains-set")
            expect(answer).to_contain_text("✗ pid.kd")
            expect(page.locator("#gains-now")).to_contain_text("kd [70, 100, 100]")
            page.fill("#kd-1", "100")

            # reference: a nudge of +5 cm in x, in the controller's DP status
            page.click("[data-nudge='x_m,0.05']")
            expect(page.locator("#ref-now-x")).to_have_text("0.050")

            # spectrum of the estimated x
            page.select_option("#fft-signal", "observer.x")
            page.click("#btn-fft")
            expect(page.locator("#fft-peak")).to_contain_text("peak")

            # recording paused, then resumed
            page.click("#btn-rec")
            expect(page.locator("#rec-state")).to_have_text("recording paused")
            page.wait_for_timeout(1500)
            page.click("#btn-rec")
            expect(page.locator("#rec-state")).to_have_text("recording")

            # manual rpm/azimuth: Thr1 (an azimuth) at 400 rpm pointing aft; the emulated drive follows
            page.click("#btn-manual")
            expect(page.locator("#mode")).to_have_text("manual")
            page.fill("#man-rpm-0", "400")
            page.fill("#man-az-0", "180")
            page.click("#btn-man-engage")
            expect(page.locator("#man-state")).to_have_text("engaged")
            page.wait_for_function("+document.getElementById('fb-rpm-0').textContent > 350")
            expect(page.locator("#fb-az-0")).to_have_text("180.0")
            page.click("#btn-man-release")
            expect(page.locator("#man-state")).to_have_text("released")

            # joystick: half surge ahead becomes the controller's force
            page.eval_on_selector("#joy-surge", "e => { e.value = 0.5; }")
            page.wait_for_function("+document.getElementById('force-x').textContent > 0")
            page.click("#btn-joy-zero")
            page.wait_for_function("+document.getElementById('force-x').textContent === 0")

            # DP again, then the emergency stop: zero rpm, latched until mode off
            page.click("#btn-dp")
            expect(page.locator("#mode")).to_have_text("dp")
            page.click("#btn-estop")
            expect(page.locator("#mode")).to_have_text("emergency_stop")
            for i in range(4):
                expect(page.locator(f"#sp-rpm-{i}")).to_have_text("0")
            page.click("#btn-dp")
            expect(answer).to_contain_text("latched")
            expect(page.locator("#mode")).to_have_text("emergency_stop")
            page.click("#btn-off")
            expect(page.locator("#mode")).to_have_text("off")

            # DP again; the markers lost from 15 s to 30 s of the run: the controller's alarm listed
            # among the faults, then gone when they are back (a loss the controller sees in DP only)
            page.click("#btn-dp")
            expect(page.locator("#mode")).to_have_text("dp")
            expect(page.locator("#faults")).to_contain_text("position lost", timeout=40_000)
            expect(page.locator("#faults")).not_to_contain_text("position lost", timeout=40_000)
            expect(page.locator("#faults")).not_to_contain_text("qualisys:")  # the link's alarms cleared
            browser.close()
        runner.send_signal(signal.SIGINT)  # the operator ends the run: bag and summary kept
        text, _ = runner.communicate(timeout=120)
    finally:
        stop_runner(runner)
    assert runner.returncode in (0, 1), text
    assert "ended by SIGINT" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ended_by"].startswith("SIGINT")

    msgs = bag_messages(out / "bag" / "bag_0.mcap")
    status, force, setpoints, feedback = (msgs[t] for t in ("/control/status", "/control/force", "/acs/setpoints",
                                                             "/acs/feedback"))
    modes = [m.mode for m in status]
    # the mode sequence the operator gave: DP, manual, DP, emergency stop, off, DP (in that order)
    seq = [modes[0]] + [b for a, b in zip(modes, modes[1:]) if b != a]
    assert seq == [1, 2, 1, 3, 0, 1], seq
    assert any(abs(m.eta_reference[0] - 0.05) < 1e-12 for m in status)
    # the manual set-points reached the drives: Thr1's feedback from the emulated ACS near 400 rpm at 180°
    thr1 = [(m.thrusters[0].rpm, m.thrusters[0].azimuth_rad) for m in feedback]
    assert any(r > 390.0 and abs(math.remainder(a - math.pi, 2 * math.pi)) < 1e-3 for r, a in thr1)
    assert any(m.thrusters[0].rpm == 400.0 for m in setpoints)
    # the joystick's force: half of the full scale in surge, exactly, in manual mode
    full = ControllerRunner(load_scenario(out / "scenario.yaml"), 0.1).joystick_full_scale
    manual_t = {_stamp(m) for m in status if m.mode == 2}
    surges = [m.wrench.force.x for m in force if _stamp(m) in manual_t]
    assert any(abs(x - 0.5 * full[0]) < 1e-9 for x in surges)
    # the emergency stop: zero rpm set-points from the first tick that says so
    first_stop = next(_stamp(m) for m in status if m.mode == 3)
    reset = next(_stamp(m) for m in status if _stamp(m) > first_stop and m.mode != 3)
    after = [m for m in setpoints if first_stop + 100_000_000 <= _stamp(m) < reset]
    assert after and all(c.rpm == 0.0 for m in after for c in m.thrusters)
    # the pause: in the bag's metadata, and no pose stamped inside it
    with open(out / "bag" / "bag_0.mcap", "rb") as fh:
        meta = {m.name: m.metadata for m in make_reader(fh).iter_metadata()}
    pauses = json.loads(meta["dp_recording"]["paused_ns"])
    assert len(pauses) == 1 and pauses[0][1] - pauses[0][0] > 1e9
    stamps = np.array([_stamp(m) for m in msgs["/qualisys/pose"]])
    assert not np.any((stamps > pauses[0][0]) & (stamps < pauses[0][1]))
    # the marker loss's alarm is in the bag too
    assert any(a.startswith("position lost") for m in status for a in m.alarms)


def test_dp_panel_attaches_to_a_run_going_on_and_its_controls_act(tmp_path):
    """``./dp panel RUN_DIR`` beside a stand-emulated run started without one: it meets the run's
    nodes through RUN_DIR/ros.json, shows them, and its commands reach the controller."""
    import urllib.request

    out = tmp_path / "run"
    runner = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.runner", "test21", "--profile", "stand-emulated",
                               "--duration", "400", "--out", str(out), "--no-cpu-latency-request"],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=runner_env(), cwd=REPO)
    panel = None
    try:
        wait_for_line(out / "logs" / "qualisys.log", "streaming", runner, 120.0)
        log = tmp_path / "panel.log"
        with log.open("w") as fh:  # its own environment: nothing of the runner's but what ros.json says
            env = {k: v for k, v in runner_env().items() if k != "ROS_DOMAIN_ID"}
            panel = subprocess.Popen([sys.executable, "-m", "dp_nodes.launch.panel", str(out)], stdout=fh,
                                     stderr=subprocess.STDOUT, env=env, cwd=REPO)
        wait_for_line(log, "panel on ", panel, 60.0)
        url = panel_url(log)

        def state() -> dict:
            with urllib.request.urlopen(url + "api/state", timeout=10) as r:
                return json.loads(r.read())

        def until(what: str, cond) -> dict:
            import time

            deadline = time.monotonic() + 60.0
            while True:
                s = state()
                if cond(s):
                    return s
                assert time.monotonic() < deadline and panel.poll() is None, f"no {what}: {s}"
                time.sleep(0.1)

        until("live pose", lambda s: s.get("pose", {}).get("valid") and s.get("status", {}).get("mode") == "dp")
        req = urllib.request.Request(url + "api/mode", data=b'{"mode": "off"}', method="POST")
        with urllib.request.urlopen(req, timeout=10) as r:
            assert json.loads(r.read()) == {"accepted": True, "message": "mode off"}
        until("mode off from the controller", lambda s: s["status"]["mode"] == "off")
    finally:
        for p in (panel, runner):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(60)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
    assert runner.returncode in (0, 1)
