"""The headless runner: ``python -m dp_nodes.launch.runner SCENARIO`` starts each node of the graph as its
own process, supervises them, stops what it started and writes ``summary.json``.

Exit codes: 0 station kept, 1 station keeping failed (DNV limits exceeded), 2 error (bad input,
a node died, the graph did not connect). Nothing starts before the whole scenario is validated.
Every child gets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and the run's ``ROS_DOMAIN_ID``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from static_tool.errors import InputError

from ..bags.read import BagError, bag_topics, project_bag, run_record
from ..config.graph import GRAPH_FILE, PLANT_REPLAY_NODES, PLANT_REPLAY_TOPICS, REPLAY_NODES, REPLAYED, load_graph
from ..config.scenario import Scenario, load_scenario, resolve_scenario, scenario_from_mapping, scenario_yaml
from ..config.stand import STAND_FILE, load_stand
from .cpu_latency import CpuLatencyRequest
from .ros_env import child_env
from .warm import START_ENV, ForkedProcess, can_fork, die_with_the_parent, fork_node, warm_up

POLL_S = 0.05
PROFILES = ("sim", "stand", "stand-emulated")
STAND_EMULATOR = "stand_emulator"
#: The stand profiles: how long the first QTM frames may take after the start [s, wall time]
STAND_CONNECT_S = 60.0
STAND_NODES_SKIPPED = ("plant",)
STOP_GRACE_S = 3.0
#: The recorder's grace after SIGINT: it drains first (at most RECORDER_DRAIN_MAX_S = 8 s, a quiet
#: machine 0.3 s), and a starved one must not be cut off with messages still to file.
RECORDER_STOP_GRACE_S = 10.0
FAILED_STOP_GRACE_S = 0.6


@dataclass
class Child:
    name: str
    proc: subprocess.Popen | ForkedProcess
    log: Path


def start_node(name: str, args: list[str], log: Path, env: dict[str, str], fork: bool) -> Child:
    """Node ``name`` as its own process: forked from this warm runner (:mod:`.warm`) or, if not
    ``fork``, ``python -m dp_nodes.nodes.NAME_node``."""
    module = f"dp_nodes.nodes.{name}_node"
    if fork:
        return Child(name, fork_node(module, [module, *args], log, env), log)
    with open(log, "wb") as fh:
        proc = subprocess.Popen([sys.executable, "-m", module, *args], stdout=fh, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True, preexec_fn=die_with_the_parent)
    return Child(name, proc, log)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="dp run", description="run a scenario through the node graph")
    p.add_argument("scenario", nargs="?", help="scenario YAML, or a shipped scenario name (test21 … test30, excite_steps …)")
    p.add_argument("--replay", type=Path, default=None, metavar="BAG",
                   help="replay a recorded run (its scenario is taken from the bag); see --use")
    p.add_argument("--use", choices=("control", "plant"), default="control",
                   help="with --replay: 'control' (default) feeds the run's motion capture, clock and actuator "
                        "state into observer -> controller -> allocator -> bridge; 'plant' drives the plant with "
                        "the run's recorded actuator feedback and records its predicted motion next to the "
                        "measured one (lockstep only)")
    p.add_argument("--rate", type=float, default=None, metavar="X",
                   help="with --replay: publish at the recorded timing, X times real time (the graph runs in "
                        "real time); default: lockstep")
    p.add_argument("--topics", nargs="+", default=None, metavar="TOPIC",
                   help="with --replay: plain playback of these topics (and /clock) at --rate (default 1); "
                        "no other node is started")
    p.add_argument("--loop", action="store_true", help="with --replay --topics: start again at the end, until Ctrl-C")
    p.add_argument("--model", type=Path, default=None, metavar="VESSEL.yaml",
                   help="with --replay of a stand bag (one without this project's dp_run record): the vessel file")
    p.add_argument("--env", type=Path, default=None, metavar="ENV.yaml",
                   help="with --replay of a stand bag: its environment (an environment: section; default calm water)")
    p.add_argument("--duration", type=float, default=None, help="override the scenario's duration [s, sim time]")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--lockstep", dest="mode", action="store_const", const="lockstep",
                      help="advance sim time only when every node has answered the step (default)")
    mode.add_argument("--realtime", dest="mode", action="store_const", const="realtime",
                      help="free-run at wall-clock speed")
    p.set_defaults(mode=None)
    p.add_argument("--no-cpu-latency-request", dest="cpu_latency_request", action="store_false",
                   help="real time: let idle CPUs sleep (by default the run holds /dev/cpu_dma_latency at 0, "
                        "see dp_nodes/cpu_latency.py; lower latency, idle CPUs spin)")
    p.add_argument("--out", type=Path, default=None, help="run directory (default out/runs/<scenario>)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field, e.g. --set allocation.method=qp")
    p.add_argument("--profile", choices=PROFILES, default="sim",
                   help="sim: against the simulator (default); stand: the real stand's QTM and ACS (--stand FILE), "
                        "in real time; stand-emulated: the same backends against the QTM and ACS emulators on "
                        "127.0.0.1 with the vessel behind them")
    p.add_argument("--stand", type=Path, default=None, metavar="STAND.yaml",
                   help="with --profile stand|stand-emulated: the stand file (default dp_nodes/config/stand.yaml)")
    p.add_argument("--graph", type=Path, default=GRAPH_FILE, help=argparse.SUPPRESS)
    p.add_argument("--quiet", action="store_true", help="print only the summary line")
    p.add_argument("--rerun", nargs="?", const="serve", default=None, metavar="URL",
                   help="stream the run live to Rerun (the recording of ./dp view, same layout): without URL serve it "
                        "on rerun+http://127.0.0.1:9876/proxy (another free port if taken; printed) for `rerun URL` "
                        "or `rerun --web-viewer --bind 127.0.0.1 URL`; with URL (e.g. rerun+http://127.0.0.1:9876/proxy) "
                        "send it to that running viewer; either way also saved to RUN_DIR/live.rrd")
    p.add_argument("--panel", nargs="?", type=int, const=0, default=None, metavar="PORT",
                   help="the operator panel with the run: a web page on http://127.0.0.1:PORT/ (default a free port; "
                        "printed), see docs/stand.md")
    return p.parse_args(argv)


def stop(children: list[Child], *, failed: bool = False) -> None:
    """SIGINT, then SIGTERM, then SIGKILL, by PID, only to the processes this runner started.

    After a clean run the recorder is stopped last, so that it files everything the others sent,
    and each signal gets :data:`STOP_GRACE_S` (the draining recorder :data:`RECORDER_STOP_GRACE_S`).
    After a failure everything is stopped at once with a
    short grace: the run is lost anyway and the runner has to answer within 2 s.
    """
    if failed:
        groups = [(children, FAILED_STOP_GRACE_S)]
    else:
        groups = [([c for c in children if c.name not in ("recorder", STAND_EMULATOR)], STOP_GRACE_S),
                  ([c for c in children if c.name == STAND_EMULATOR], STOP_GRACE_S),
                  ([c for c in children if c.name == "recorder"], RECORDER_STOP_GRACE_S)]
    for group, grace in groups:
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            alive = [c for c in group if c.proc.poll() is None]
            if not alive:
                break
            for c in alive:
                c.proc.send_signal(sig)
            deadline = time.monotonic() + grace
            while time.monotonic() < deadline and any(c.proc.poll() is None for c in alive):
                time.sleep(0.02)


def tail(path: Path, n: int = 6) -> str:
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError:
        return ""
    return "\n".join("    " + line for line in lines[-n:])


class Interrupted(Exception):
    """The runner itself got SIGINT/SIGTERM: stop everything it started, then exit 2."""


def _interrupt(signum: int, _frame: object) -> None:
    raise Interrupted(signal.Signals(signum).name)


def replay_plan(args: argparse.Namespace, graph, bag: Path) -> tuple[tuple[str, ...], str, dict[str, list[str]]]:
    """(nodes to start, the node whose end is the run's end, extra arguments per node) of a replay."""
    replay = ["--bag", str(bag.resolve())]
    if args.rate is not None:
        replay += ["--rate", repr(args.rate)]
    if args.topics:
        present = bag_topics(bag)
        absent = [t for t in args.topics if t not in present]
        if absent:
            raise BagError(f"{bag}: no topic {', '.join(absent)} (it has {', '.join(present) or 'none'})")
        return ("replay",), "replay", {"replay": [*replay, "--use", "play", "--topics", *args.topics,
                                                  *(["--loop"] if args.loop else [])]}
    if args.use == "plant":
        return PLANT_REPLAY_NODES, "plant", {"replay": [*replay, "--use", "plant"], "plant": ["--imposed"],
                                             "recorder": ["--record", *PLANT_REPLAY_TOPICS]}
    keys = [k for k, t in graph.topics.items() if k in REPLAYED or t.publisher in REPLAY_NODES]
    return REPLAY_NODES, "replay", {"replay": replay, "recorder": ["--record", *keys]}


def check_modes(args: argparse.Namespace) -> None:
    """Settle --lockstep/--realtime/--rate/--topics/--loop/--use, or say which combination is wrong."""
    if args.profile != "sim":
        if args.replay is not None:
            raise InputError("argument", "--replay", "given", f"--profile {args.profile} runs the stand, not a bag")
        if args.mode == "lockstep":
            raise InputError("argument", "--lockstep", "given", f"--profile {args.profile} runs on the wall clock")
        args.mode = "realtime"
    elif args.stand is not None:
        raise InputError("argument", "--stand", str(args.stand), "is for --profile stand|stand-emulated")
    if args.replay is None:
        for flag, given in (("--rate", args.rate is not None), ("--topics", bool(args.topics)), ("--loop", args.loop),
                            ("--use", args.use != "control"), ("--model", args.model is not None),
                            ("--env", args.env is not None)):
            if given:
                raise InputError("argument", flag, "given", "is an option of a replay (--replay BAG)")
        args.mode = args.mode or "lockstep"
        return
    if args.rate is not None and not (args.rate > 0.0 and args.rate < float("inf")):
        raise InputError("argument", "--rate", args.rate, "give a positive playback speed factor")
    if args.topics:
        if args.mode == "lockstep":
            raise InputError("argument", "--lockstep", "given", "plain playback (--topics) runs at --rate X")
        args.mode, args.rate = "realtime", args.rate or 1.0
        return
    if args.loop:
        raise InputError("argument", "--loop", "given", "is for plain playback (--topics): the graph's sim time "
                         "cannot run backwards")
    if args.use == "plant" and (args.rate is not None or args.mode == "realtime"):
        raise InputError("argument", "--use plant", "with --rate/--realtime", "replay against the plant is lockstep only")
    if args.rate is not None:
        if args.mode == "lockstep":
            raise InputError("argument", "--rate", args.rate, "is real-time playback; leave out --lockstep")
        args.mode = "realtime"
    args.mode = args.mode or "lockstep"


def scenario_of_replay(bag: Path, overrides: list[str], duration_s: float | None) -> Scenario:
    """The scenario of the run in ``bag`` (its ``dp_run`` record) with ``overrides`` applied. A
    relative vessel path in the recorded scenario (bags made before the scenario as run held an
    absolute one) is relative to the recorded scenario file's folder."""
    record = run_record(bag)
    recorded_file = record.get("scenario_file")
    base = Path(recorded_file).parent if recorded_file else bag.parent
    return scenario_from_mapping(json.loads(record["scenario_yaml"]), f"{bag} (dp_run scenario)", base,
                                 overrides=overrides, duration_s=duration_s)


def _clipped(duration: float | None, available: float, source: Path) -> float | None:
    if duration is not None and duration > available + 1e-9:
        print(f"dp run: --duration {duration:g} s is past the last sample of {source} at {available:g} s: "
              f"replaying {available:g} s", file=sys.stderr)
        return available
    return duration


def replay_source(args: argparse.Namespace, graph) -> tuple[Path, float | None, Path]:
    """(bag to replay, duration to use, run directory). A project bag as it is; a stand bag (no
    ``dp_run`` record: any rosbag2 directory or .mcap, wall-clock stamps, jitter) put on the tick grid
    into RUN_DIR/input/bag_0.mcap with a scenario from ``--model``/``--env`` (dp_nodes.bags.replayable)."""
    from ..bags.read import topic_counts

    source = Path(args.replay)
    bag = project_bag(source)
    if bag is not None:
        for flag in ("model", "env"):
            if getattr(args, flag) is not None:
                raise InputError("argument", f"--{flag}", str(getattr(args, flag)),
                                 "is for a stand bag; a bag of this project carries its scenario (use --set)")
        with open(bag, "rb") as f:
            from mcap.reader import make_reader

            summary = make_reader(f).get_summary()
        end = summary.statistics.message_end_time / 1e9 if summary is not None and summary.statistics else None
        duration = _clipped(args.duration, end, source) if end is not None else args.duration
        if summary is None:
            topic_counts(bag)  # the one-line error naming ./dp bag repair
        return bag, duration, (args.out or Path("out") / "replays" / bag.parent.parent.name).resolve()
    from ..bags.measured import read_measured_run
    from ..bags.replayable import stand_record, write_lockstep_bag

    if args.model is None:
        raise BagError(f"{source}: a stand bag (no dp_run record of this project): give --model VESSEL.yaml "
                       "(and --env ENV.yaml if the tank was not calm)")
    run = read_measured_run(source)
    step = graph.step_s
    available = math.floor((min(run.pose.t_s[-1], run.feedback.t_s[-1]) + 0.5 * step) / step) * step
    duration = _clipped(args.duration, available, source) or available
    first = next(i for i, ok in enumerate(run.pose.valid.tolist()) if ok)
    x, y, psi = (float(v) for v in run.pose.eta_tank[first])
    pose = {"x_m": x, "y_m": y, "heading_deg": math.degrees(psi)}
    env_raw: object = {}
    if args.env is not None:
        from static_tool.fields import read_yaml

        env_raw, _ = read_yaml(args.env)
        if isinstance(env_raw, dict) and "environment" in env_raw:
            env_raw = env_raw["environment"]
    raw = {"name": f"stand bag {run.name}", "vessel": str(Path(args.model).resolve()), "duration_s": duration,
           "initial": pose, "reference": pose, "environment": env_raw or {}}
    out = (args.out or Path("out") / "replays" / run.name).resolve()
    converted = out / "input" / "bag_0.mcap"
    notes = write_lockstep_bag(run, converted, graph, duration, stand_record(raw, str(source), run))
    for note in (*run.notes, *notes):
        print(f"dp run: {source}: {note}", file=sys.stderr)
    return converted, duration if args.duration is not None else None, out


def run(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)
    signal.signal(signal.SIGINT, _interrupt)
    extra: dict[str, list[str]] = {}
    try:
        graph = load_graph(args.graph)
        check_modes(args)
        nodes, driver = graph.nodes, "plant"
        if args.replay is not None:
            bag, args.duration, out = replay_source(args, graph)  # --duration clipped to the bag's end
            scenario = scenario_of_replay(bag, args.set, args.duration)
            nodes, driver, extra = replay_plan(args, graph, bag)
        elif args.scenario is None:
            raise InputError("argument", "SCENARIO", "<missing>", "give a scenario (or --replay BAG)")
        else:
            given = resolve_scenario(args.scenario)
            scenario = load_scenario(given, overrides=args.set, duration_s=args.duration)
            out = (args.out or Path("out") / "runs" / given.stem).resolve()
        if args.profile != "sim":
            load_stand(args.stand or STAND_FILE)  # refused here, in one line, before anything starts
    except (InputError, BagError) as exc:
        print(f"dp run: {exc}", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    # The scenario as run (--set and --duration applied, the vessel path absolute): what every node
    # loads, and what loads again to the same scenario.
    scenario_path = out / "scenario.yaml"
    scenario_path.write_text(scenario_yaml(scenario), encoding="utf-8")
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    if args.rerun is not None:  # one more node, the live Rerun view; the clock driver waits for it (RUN_DIR/graph.yaml)
        from ..view.rerun_log import live_setup

        args.graph, nodes, extra["rerun"] = live_setup(args.rerun, args.graph, out, nodes)
    if args.panel is not None:  # one more node; in the graph's subscriber lists already, so waited for
        nodes = ("panel", *nodes)
        extra["panel"] = ["--panel-port", str(args.panel)]
    env = child_env(dict(os.environ))
    # small matrices everywhere: BLAS threads would only compete with the other nodes for the cores
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env.setdefault("OMP_NUM_THREADS", "1")
    common = ["--scenario", str(scenario_path), "--graph", str(Path(args.graph).resolve()),
              "--mode", args.mode, "--out", str(out), "--run-nodes", ",".join(nodes)]
    if args.duration is not None:  # in the file already; plain playback (--topics) also reads it as its end
        common += ["--duration", repr(args.duration)]
    children: list[Child] = []
    failed = True  # until the run has ended cleanly
    cpu_latency = CpuLatencyRequest(0)
    if args.mode == "realtime" and args.cpu_latency_request:
        cpu_latency.acquire()
        if not cpu_latency.held:
            print(f"dp run: CPU wake-up latency request {cpu_latency.status}; latency may be higher", file=sys.stderr)
    t0 = time.monotonic()
    stand_file = out / "stand.yaml"
    try:
        if args.profile != "sim":
            nodes = tuple(n for n in nodes if n not in STAND_NODES_SKIPPED)
            driver = "qualisys"
            stand_file.unlink(missing_ok=True)
            template = (args.stand or STAND_FILE).resolve()
            if args.profile == "stand-emulated":
                log = logs / f"{STAND_EMULATOR}.log"
                with open(log, "wb") as fh:
                    proc = subprocess.Popen([sys.executable, "-m", "dp_nodes.emulators.stand", "--scenario", str(scenario_path),
                                             "--stand", str(template), "--out", str(stand_file)],
                                            stdout=fh, stderr=subprocess.STDOUT, env=env, start_new_session=True,
                                        preexec_fn=die_with_the_parent)
                children.append(Child(STAND_EMULATOR, proc, log))
                while not stand_file.exists():
                    if proc.poll() is not None or time.monotonic() - t0 > STAND_CONNECT_S:
                        print(f"dp run: the emulated stand did not start; its log {log}:\n{tail(log)}", file=sys.stderr)
                        return 2
                    time.sleep(POLL_S)
            else:
                stand_file.write_text(template.read_text(encoding="utf-8"), encoding="utf-8")
            for name in ("qualisys", "actuator_bridge"):
                extra[name] = [*extra.get(name, []), "--stand", str(stand_file)]
            common[common.index("--run-nodes") + 1] = ",".join(nodes)
        why_not_fork = can_fork(env) or warm_up()
        if why_not_fork and not args.quiet and os.environ.get(START_ENV) != "exec":
            print(f"dp run: starting each node with its own interpreter ({why_not_fork})", file=sys.stderr)
        for name in nodes:
            children.append(start_node(name, [*common, *extra.get(name, [])], logs / f"{name}.log", env, not why_not_fork))
        # who is who, for the operator (and the tests that kill a node on purpose)
        (out / "pids.json").write_text(json.dumps({c.name: c.proc.pid for c in children}), encoding="utf-8")
        # where the run's nodes meet: ./dp panel RUN_DIR attaches to them
        (out / "ros.json").write_text(json.dumps({k: env.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
                                                 | {"graph": str(Path(args.graph).resolve()), "mode": args.mode}),
                                      encoding="utf-8")
        if args.panel is not None:
            panel = next(c for c in children if c.name == "panel")
            _announce_panel(panel, t0, args.quiet)
        if not args.quiet:
            nodes_word = "node" if len(children) == 1 else "nodes"
            print(f"dp run: {scenario.name}: {len(children)} {nodes_word} started ({args.mode}, ROS_DOMAIN_ID "
                  f"{env.get('ROS_DOMAIN_ID')}), {scenario.duration_s:.0f} s of sim time", file=sys.stderr)
        plant = next(c for c in children if c.name == driver)
        if args.profile != "sim":
            return _supervise_stand(children, plant, scenario, graph, out, t0, args, cpu_latency)
        # a generous wall-time budget: connection plus the run at 1x in real time, or lockstep
        if args.loop:
            budget = float("inf")  # until Ctrl-C
        elif args.mode == "realtime":
            budget = 90.0 + scenario.duration_s * 1.5 / (args.rate or 1.0)
        else:
            budget = 90.0 + scenario.duration_s * 2.0
        while True:
            time.sleep(POLL_S)
            dead = [c for c in children if c is not plant and c.proc.poll() is not None]
            if dead:
                c = dead[0]
                print(f"dp run: node '{c.name}' (pid {c.proc.pid}) stopped with exit code {c.proc.returncode} "
                      f"during the run; its log {c.log}:\n{tail(c.log)}", file=sys.stderr)
                return 2
            rc = plant.proc.poll()
            if rc is not None:
                if rc != 0:
                    print(f"dp run: node '{driver}' (pid {plant.proc.pid}) stopped with exit code {rc}; its log "
                          f"{plant.log}:\n{tail(plant.log)}", file=sys.stderr)
                    return 2
                break
            if time.monotonic() - t0 > budget:
                print(f"dp run: the run did not finish within {budget:.0f} s of wall time", file=sys.stderr)
                return 2
        wall = time.monotonic() - t0
        failed = False
        stop(children)
        if args.topics:
            print(f"dp run: played {', '.join(args.topics)} of {args.replay} at x{args.rate:g} in {wall:.1f} s")
            return 0
        if not _recorder_ok(children):
            return 2
        from ..loop.summary import compare_prediction  # read the bag; no ROS needed

        if args.replay is not None and args.use == "plant":
            comparison = compare_prediction(out / "bag" / "bag_0.mcap", graph)
            (out / "prediction.json").write_text(json.dumps(comparison, indent=2), encoding="utf-8")
            print(comparison["text"])
            print(f"dp run: bag {out / 'bag' / 'bag_0.mcap'} (predicted /sim/truth next to measured "
                  f"/qualisys/pose), comparison {out / 'prediction.json'}")
            return 0
        return _summary(out, scenario, graph, wall_time_s=wall, mode=args.mode, cpu_latency_request=cpu_latency.status)
    except Interrupted as exc:
        if args.loop:  # a looped playback ends this way
            failed = False
            print("dp run: playback stopped", file=sys.stderr)
            return 0
        print(f"dp run: interrupted ({exc}); stopping the nodes", file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C must not cut the clean-up short
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        stop(children, failed=failed)
        cpu_latency.release()


def _supervise_stand(children: list[Child], qualisys: Child, scenario: Scenario, graph, out: Path, t0: float,
                     args: argparse.Namespace, cpu_latency: CpuLatencyRequest) -> int:
    """A stand run: wait for QTM's first frames, run the scenario's duration on the wall clock (or
    until SIGINT/SIGTERM: the operator ends the run), stop everything (the bridge writes zero rpm
    as it stops), summarise the bag."""
    def dead() -> Child | None:
        return next((c for c in children if c.proc.poll() is not None), None)

    while "streaming" not in qualisys.log.read_text(errors="replace"):
        if (c := dead()) is not None or time.monotonic() - t0 > STAND_CONNECT_S:
            why = (f"node '{c.name}' (pid {c.proc.pid}) stopped with exit code {c.proc.returncode}" if c is not None
                   else f"no frames from QTM within {STAND_CONNECT_S:.0f} s")
            log = (c or qualisys).log
            print(f"dp run: {why}; its log {log}:\n{tail(log)}", file=sys.stderr)
            return 2
        time.sleep(POLL_S)
    start = time.monotonic()
    if not args.quiet:
        print(f"dp run: QTM streaming after {start - t0:.1f} s; running {scenario.duration_s:g} s on the wall clock",
              file=sys.stderr)
    ended_by = None
    try:
        while time.monotonic() - start < scenario.duration_s:
            if (c := dead()) is not None:
                print(f"dp run: node '{c.name}' (pid {c.proc.pid}) stopped with exit code {c.proc.returncode} during "
                      f"the run; its log {c.log}:\n{tail(c.log)}", file=sys.stderr)
                return _after_a_death(children, c, out, scenario, graph, args)
            time.sleep(POLL_S)
    except Interrupted as exc:  # on the stand, Ctrl-C ends the run as its operator wants: bag and summary kept
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        ended_by = f"{exc} after {time.monotonic() - start:.1f} s"
        print(f"dp run: ended by {ended_by} of {scenario.duration_s:g} s; stopping the nodes", file=sys.stderr)
    wall = time.monotonic() - t0
    stop(children)
    if not _recorder_ok(children):
        return 2
    return _summary(out, scenario, graph, wall_time_s=wall, mode="realtime", profile=args.profile,
                    cpu_latency_request=cpu_latency.status, **({"ended_by": ended_by} if ended_by else {}))


def _after_a_death(children: list[Child], died: Child, out: Path, scenario: Scenario, graph,
                   args: argparse.Namespace) -> int:
    """A stand run's node died. The drives must not be left to the last set-points: the ACS link
    zeroes them once the chain has been silent for ``acs.setpoint_timeout_s`` (and the ACS's
    watchdog, if the bridge itself died). The runner keeps the rest running that long and a second
    more, so that the bag has the reaction and its alarm, then stops them cleanly (the bridge's
    last write is zero rpm, the recorder last) and summarises what was recorded: exit 2."""
    if died.name != "recorder":
        stand = load_stand(out / "stand.yaml")
        grace = (stand.acs.setpoint_timeout_s if stand.acs is not None else 0.0) + 1.0
        print(f"dp run: keeping the other nodes {grace:g} s (the set-points' timeout and a second), then stopping",
              file=sys.stderr)
        deadline = time.monotonic() + grace
        while time.monotonic() < deadline:
            time.sleep(POLL_S)
    stop(children)
    if _recorder_ok(children):
        _summary(out, scenario, graph, mode="realtime", profile=args.profile, ended_by=f"node {died.name} died")
    return 2


def _announce_panel(panel: Child, t0: float, quiet: bool) -> None:
    """Print the panel's address once it serves (at most STAND_CONNECT_S)."""
    while time.monotonic() - t0 < STAND_CONNECT_S and panel.proc.poll() is None:
        for line in panel.log.read_text(errors="replace").splitlines():
            if line.startswith("panel on "):
                if not quiet:
                    print(f"dp run: operator {line} (127.0.0.1 only)", file=sys.stderr)
                return
        time.sleep(POLL_S)


def _recorder_ok(children: list[Child]) -> bool:
    """Whether the recorder ended cleanly (else said, with its log's tail)."""
    rec = next(c for c in children if c.name == "recorder")
    if rec.proc.returncode != 0:
        print(f"dp run: the recorder stopped with exit code {rec.proc.returncode}; its log {rec.log}:\n"
              f"{tail(rec.log)}", file=sys.stderr)
    return rec.proc.returncode == 0


def _summary(out: Path, scenario: Scenario, graph, **about: object) -> int:
    """The run's summary from its bag (``about``: how it ran), written and printed; the exit code."""
    from ..loop.summary import summarise  # read the bag; no ROS needed

    summary = summarise(out / "bag" / "bag_0.mcap", scenario, graph)
    summary.update(about)
    (out / "summary.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    print(summary["text"])
    print(f"dp run: bag {out / 'bag' / 'bag_0.mcap'}, summary {out / 'summary.json'}")
    return 0 if summary["kept"] or not summary["evaluated"] else 1


def main() -> None:
    sys.exit(run())


if __name__ == "__main__":
    main()
