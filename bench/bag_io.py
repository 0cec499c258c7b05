"""Bag I/O of the DP node graph, the two figures of issue 4:

1. recorder throughput: the real recorder process (dp_nodes.nodes.recorder_node, --mode realtime, so it
   answers no lockstep step) fed from this process, with rclpy, on the graph's own topics with their
   types, QoS and proportions, at 20x, 40x, 80x ... the graph's normal message rate (the sum of
   graph.yaml's rate_hz: messages per second at 1x real time), --seconds per level, each trial a
   fresh recorder stopped cleanly (SIGINT, as the runner does) and its bag read back. "Sustained
   without loss" = every published (topic, stamp) is in the bag; a level passes when one of its
   --trials does (every trial is printed: the machine is shared). Target >= 20x. The messages are
   the reference run bags/test29's, re-serialised with today's message classes, re-stamped (sim time
   on, in the plant's 0.05 s steps) and published as raw CDR bytes, as the replayer does, so that
   the publisher is not the bottleneck: its achieved rate and how late it fell behind its schedule
   are printed. The first lossy level is run once more with a bare subscriber whose reader queue is
   deep beside the recorder: if it gets everything, the transport delivered the messages and the
   recorder's (KEEP_LAST) reader queue dropped them; else the publisher's writer history did.
2. `./dp view RUN --save OUT.rrd` for a 30-min run (test 29: 20 s build-up + 30 min, lockstep through
   the node graph, made once and cached in out/bench/bag_io/run30), best of 3: the subprocess's wall
   time, as a user sees it, and the conversion function alone (dp_nodes.view.cli.build_recording).
   Target <= 10 s.

Run: ./dp python bench/bag_io.py [--seconds 3] [--trials 3] [--skip throughput|view] [--regen]
Every process it starts keeps ROS 2 discovery on loopback, in ROS_DOMAIN_ID --domain-id (72).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import resource
import shutil
import signal
import struct
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

import numpy as np  # noqa: E402
from machine import machine  # noqa: E402
from mcap.reader import make_reader  # noqa: E402

from dp_nodes.bags.read import topic_counts  # noqa: E402
from dp_nodes.config.graph import GraphConfig, QosSpec, load_graph  # noqa: E402
from dp_nodes.config.scenario import resolve_scenario  # noqa: E402
from dp_nodes.launch.ros_env import child_env  # noqa: E402
from dp_nodes.loop.lockstep import NS  # noqa: E402

REFERENCE_BAG = REPO / "bags" / "test29" / "bag" / "bag_0.mcap"
TEMPLATES_PER_TOPIC = 64
THROUGHPUT_TARGET = 20.0     # x the graph's normal message rate
VIEW_TARGET_S = 10.0
PROBE_DEPTH = 100_000        # the diagnostic subscriber's reader queue: never the one that overflows
RAMP_S = 20.0                # the build-up before the 30-min exposure (as bench/graph_speed.py)
_TIME = struct.Struct("<iI")  # builtin_interfaces/Time right after the 4-byte CDR header (as the recorder reads it)


def normal_rate(graph: GraphConfig) -> float:
    """Messages per wall second of the whole graph at 1x real time."""
    return sum(t.rate_hz for t in graph.topics.values())


# --------------------------------------------------------------------------------------------- #
# 1. recorder throughput


def cpu_s(pid: int) -> float:
    """User + system CPU time of a process so far [s] (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def machine_busy_s() -> float:
    """CPU time all cores have spent busy so far [s] (/proc/stat: everything but idle and iowait)."""
    f = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    return (sum(f[:8]) - f[3] - f[4]) / os.sysconf("SC_CLK_TCK")


def templates(graph: GraphConfig) -> dict[str, list[bytes]]:
    """Per topic key, real payloads of the reference run re-serialised with today's classes."""
    from rclpy.serialization import deserialize_message, serialize_message

    from dp_nodes.nodes.node_common import message_class

    by_name = {t.name: t for t in graph.topics.values()}
    raw: dict[str, list[bytes]] = {k: [] for k in graph.topics}
    with open(REFERENCE_BAG, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages(topics=list(by_name)):
            lst = raw[by_name[ch.topic].key]
            if len(lst) < TEMPLATES_PER_TOPIC:
                lst.append(m.data)
    out = {}
    for key, lst in raw.items():
        if not lst:
            sys.exit(f"bag_io: {REFERENCE_BAG} has no {graph.topics[key].name}")
        cls = message_class(graph.topics[key].type)
        out[key] = [bytes(serialize_message(deserialize_message(d, cls))) for d in lst]
    return out


@dataclass
class Level:
    multiple: float
    groups: list[tuple[float, list[tuple[str, bytes]]]]   # (wall offset [s], [(topic key, CDR)]) in order
    expected: dict[str, set[int]]                          # topic key -> stamps [ns]


def build_level(graph: GraphConfig, tmpl: dict[str, list[bytes]], multiple: float, seconds: float) -> Level:
    """``seconds`` of wall time at ``multiple`` x real time: each plant step's messages, stamped."""
    dt_ns = round(graph.plant_dt_s * NS)
    n_steps = int(round(multiple * seconds / graph.plant_dt_s))
    every = {k: graph.every_n_plant_steps(k) for k in graph.topics}
    groups: list[tuple[float, list[tuple[str, bytes]]]] = []
    expected: dict[str, set[int]] = {k: set() for k in graph.topics}
    used = dict.fromkeys(graph.topics, 0)
    for j in range(1, n_steps + 1):
        t = j * dt_ns
        batch = []
        for key in graph.topics:
            if j % every[key]:
                continue
            src = tmpl[key][used[key] % len(tmpl[key])]
            used[key] += 1
            buf = bytearray(src)
            _TIME.pack_into(buf, 4, t // NS, t % NS)
            batch.append((key, bytes(buf)))
            expected[key].add(t)
        if batch:
            groups.append((t / NS / multiple, batch))
    return Level(multiple, groups, expected)


def start_recorder(out: Path, env: dict[str, str], scenario: Path, graph_file: Path) -> tuple[subprocess.Popen, Path]:
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    log = out / "recorder.log"
    with open(log, "wb") as fh:
        proc = subprocess.Popen([sys.executable, "-m", "dp_nodes.nodes.recorder_node", "--scenario", str(scenario),
                                 "--graph", str(graph_file), "--mode", "realtime", "--out", str(out)],
                                stdout=fh, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    return proc, log


def stop_process(proc: subprocess.Popen, grace_s: float = 10.0) -> int:
    """SIGINT, then SIGTERM, then SIGKILL, to this one PID (as dp_nodes.launch.runner.stop)."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        if proc.poll() is not None:
            break
        proc.send_signal(sig)
        try:
            proc.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            continue
    return proc.wait()


def wait_idle(pid: int, timeout_s: float = 30.0, window_s: float = 0.1, quiet_windows: int = 3) -> float:
    """Wait until the process takes at most one clock tick of CPU per window, ``quiet_windows`` in a
    row; returns how long it was still busy [s] (to a window)."""
    tick = 1.0 / os.sysconf("SC_CLK_TCK")
    t0 = time.monotonic()
    quiet = 0
    last = cpu_s(pid)
    while time.monotonic() - t0 < timeout_s and quiet < quiet_windows:
        time.sleep(window_s)
        now = cpu_s(pid)
        quiet = quiet + 1 if now - last <= tick * 1.01 else 0
        last = now
    return max(time.monotonic() - t0 - quiet_windows * window_s, 0.0)


def bag_stamps(bag: Path, graph: GraphConfig) -> dict[str, Counter]:
    key_of = {t.name: t.key for t in graph.topics.values()}
    got: dict[str, Counter] = {k: Counter() for k in graph.topics}
    with open(bag, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages():
            if ch.topic in key_of:
                got[key_of[ch.topic]][m.log_time] += 1
    return got


@dataclass
class LevelResult:
    multiple: float
    target_rate: float
    published: int
    publish_s: float
    recorder_cpu: float      # share of one core while publishing
    publisher_cpu: float
    others_cpu: float        # cores' worth of CPU the rest of the machine used meanwhile
    busy_cores: float        # the whole machine, cores busy
    drain_s: float           # the recorder still busy after the last publish
    late: list[float]        # per published group, how far the publisher was behind its schedule [s]
    recorded: int = 0
    missing: dict[str, int] = field(default_factory=dict)
    duplicates: int = 0
    lost_late_s: float = 0.0  # median lateness of the lost messages' groups
    probe_missing: dict[str, int] | None = None
    probe_recorder_lost: int = 0
    probe_busy_cores: float = 0.0

    @property
    def late_max_s(self) -> float:
        return max(self.late, default=0.0)

    @property
    def late_p99_s(self) -> float:
        return float(np.percentile(self.late, 99)) if self.late else 0.0

    @property
    def achieved(self) -> float:
        return self.published / self.publish_s

    @property
    def lost(self) -> int:
        return sum(self.missing.values())


def run_level(node, pubs: dict, graph: GraphConfig, graph_file: Path, level: Level, out: Path, env: dict[str, str],
              scenario: Path, *, probe: bool = False, renice: int | None = None) -> LevelResult:
    """One trial: a fresh recorder (and the probe), ``level`` published, a clean stop, the bag read."""
    gone = time.monotonic() + 10.0  # the previous trial's recorder must be unmatched first
    while any(p.get_subscription_count() for p in pubs.values()) and time.monotonic() < gone:
        time.sleep(0.05)
    proc, log = start_recorder(out, env, scenario, graph_file)
    probe_proc = None
    try:
        if probe:
            probe_proc = subprocess.Popen([sys.executable, __file__, "--probe-out", str(out / "probe.json"),
                                           "--graph", str(graph_file)], env=env, start_new_session=True)
        r = _publish_and_stop(pubs, graph, level, proc, log, probe_proc, renice)
    finally:  # whatever happened (an error, Ctrl-C): nothing this started outlives it
        for child in (probe_proc, proc):
            if child is not None and child.poll() is None:
                stop_process(child, grace_s=3.0)
    if probe_proc is not None:
        seen = json.loads((out / "probe.json").read_text())
        r.probe_missing = {k: len(v - set(seen.get(k, []))) for k, v in level.expected.items()}
    bag = out / "bag" / "bag_0.mcap"
    if proc.returncode != 0 or not (out / "bag" / "metadata.yaml").is_file():
        sys.exit(f"bag_io: the recorder did not stop cleanly (exit {proc.returncode}); its log {log}")
    got = bag_stamps(bag, graph)
    r.missing = {k: len(v - set(got[k])) for k, v in level.expected.items()}
    r.duplicates = sum(c - 1 for cnt in got.values() for c in cnt.values() if c > 1)
    r.recorded = sum(sum(c.values()) for c in got.values())
    # how late the publisher was with the messages that were lost (a catch-up burst?)
    late_of = {(key, _stamp(data)): lg for (_, batch), lg in zip(level.groups, r.late) for key, data in batch}
    lost_late = [late_of[(k, t)] for k, v in level.expected.items() for t in v - set(got[k])]
    r.lost_late_s = float(np.median(lost_late)) if lost_late else 0.0
    return r


def _publish_and_stop(pubs: dict, graph: GraphConfig, level: Level, proc: subprocess.Popen, log: Path,
                      probe_proc: subprocess.Popen | None, renice: int | None) -> LevelResult:
    from rclpy.duration import Duration

    want = 2 if probe_proc is not None else 1
    deadline = time.monotonic() + 30.0
    while any(p.get_subscription_count() < want for p in pubs.values()):
        if proc.poll() is not None:
            sys.exit(f"bag_io: the recorder stopped ({proc.returncode}) before it subscribed; its log {log}")
        if time.monotonic() > deadline:
            sys.exit(f"bag_io: the recorder did not subscribe to every topic within 30 s; its log {log}")
        time.sleep(0.05)
    time.sleep(0.5)  # let the matching finish both ways (as the clock driver's SETTLE_S)
    if renice is not None:  # diagnostic: every thread of the recorder (Linux niceness is per thread)
        for task in Path(f"/proc/{proc.pid}/task").iterdir():
            os.setpriority(os.PRIO_PROCESS, int(task.name), renice)
    rec_cpu0, pub_cpu0, all0 = cpu_s(proc.pid), time.process_time(), machine_busy_s()
    probe_cpu0 = cpu_s(probe_proc.pid) if probe_proc is not None else 0.0
    # no collector pauses in the publishing loop (a late publisher catches up in a burst)
    gc.collect()
    gc.disable()
    late = []
    t0 = time.perf_counter()
    published = 0
    try:
        for offset, batch in level.groups:
            lag = t0 + offset - time.perf_counter()
            if lag > 0:
                time.sleep(lag)
            late.append(max(-lag, 0.0))
            for key, data in batch:
                pubs[key].publish(data)
            published += len(batch)
        t_pub = time.perf_counter() - t0
    finally:
        gc.enable()
    rec_cpu = (cpu_s(proc.pid) - rec_cpu0) / t_pub
    pub_cpu = (time.process_time() - pub_cpu0) / t_pub
    probe_cpu = (cpu_s(probe_proc.pid) - probe_cpu0) / t_pub if probe_proc is not None else 0.0
    busy = (machine_busy_s() - all0) / t_pub
    others = max(busy - rec_cpu - pub_cpu - probe_cpu, 0.0)
    for p in pubs.values():
        p.wait_for_all_acked(Duration(seconds=10))
    drain = wait_idle(proc.pid)
    if probe_proc is not None:
        wait_idle(probe_proc.pid)
        stop_process(probe_proc)
    stop_process(proc)
    return LevelResult(level.multiple, level.multiple * normal_rate(graph), published, t_pub, rec_cpu, pub_cpu,
                       others, busy, drain, late)


def probe_main(out: Path, graph_file: Path) -> int:
    """A bare subscriber (the graph's reliability and durability, but a reader queue PROBE_DEPTH deep;
    raw, notes stamps only): did the transport deliver the messages the recorder lacks?"""
    import rclpy

    from dp_nodes.nodes.node_common import message_class, qos_profile

    graph = load_graph(graph_file)
    rclpy.init()
    node = rclpy.create_node("bag_io_probe", start_parameter_services=False, enable_rosout=False)
    seen: dict[str, list[int]] = {k: [] for k in graph.topics}
    def note(key: str) -> Callable[[bytes], None]:
        return lambda data: seen[key].append(_stamp(data))

    for key, t in graph.topics.items():
        qos = qos_profile(t.qos)
        qos.depth = PROBE_DEPTH  # history is not matched between writer and reader: any depth connects
        node.create_subscription(message_class(t.type), t.name, note(key), qos, raw=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        out.write_text(json.dumps(seen))
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _stamp(data: bytes) -> int:
    sec, nsec = _TIME.unpack_from(data, 4)
    return sec * NS + nsec


def throughput(args: argparse.Namespace, env: dict[str, str]) -> None:
    import rclpy

    from dp_nodes.nodes.node_common import message_class, qos_profile

    graph = load_graph(args.graph)
    base = normal_rate(graph)
    scenario = resolve_scenario("test29").resolve()
    tmpl = templates(graph)
    size = sum(len(tmpl[k][0]) * t.rate_hz for k, t in graph.topics.items()) / base
    print(f"1  recorder throughput: normal rate {base:.0f} msg/s (sum of the {len(graph.topics)} topics' rate_hz in "
          f"graph.yaml), {size:.0f} B/message on average; QoS {qos_note(graph)}; {args.seconds:.0f} s per level, "
          "a fresh recorder (--mode realtime) each")
    shutil.rmtree(args.out / "recorder", ignore_errors=True)  # this run's bags only
    rclpy.init()
    node = rclpy.create_node("bag_io_bench", start_parameter_services=False, enable_rosout=False)
    pubs = {k: node.create_publisher(message_class(t.type), t.name, qos_profile(t.qos)) for k, t in graph.topics.items()}
    levels: list[list[LevelResult]] = []  # per level, its trials
    capped = False
    deepest = max(t.qos.depth for t in graph.topics.values())
    try:
        multiple = THROUGHPUT_TARGET
        while multiple <= args.max_multiple:
            level = build_level(graph, tmpl, multiple, args.seconds)
            trials: list[LevelResult] = []
            for i in range(args.trials):
                r = run_level(node, pubs, graph, args.graph, level, args.out / "recorder" / f"x{multiple:.0f}-{i + 1}",
                              env, scenario, renice=args.recorder_nice)
                trials.append(r)
                print("   " + _level_line(r, i + 1, args.trials))
                if not r.lost:
                    break
            levels.append(trials)
            r = trials[-1]
            if r.achieved < 0.95 * r.target_rate:
                capped = True  # the publisher cannot go faster
                break
            # past the first lossy level, go on while only the shallower queue(s) lose: where do the deep ones?
            deep_loss = any(v and graph.topics[k].qos.depth >= deepest for t in trials for k, v in t.missing.items())
            if r.lost and (deep_loss or not args.past_loss):
                break
            multiple *= 2
        first = next((min(t, key=lambda r: r.lost) for t in levels if t[-1].lost), None)
        if first is not None and args.probe:
            level = build_level(graph, tmpl, first.multiple, args.seconds)
            again = run_level(node, pubs, graph, args.graph, level,
                              args.out / "recorder" / f"x{first.multiple:.0f}-probe", env, scenario, probe=True,
                              renice=args.recorder_nice)
            pm = again.probe_missing or {}
            print(f"   {first.multiple:5.0f}x  again, beside the recorder a bare subscriber (same reliability, reader "
                  f"queue {PROBE_DEPTH} deep): published {again.achieved:.0f} msg/s, others {again.others_cpu:.1f} cores; "
                  f"the recorder lost {again.lost}{' (' + _per_topic(again.missing) + ')' if again.lost else ''}, "
                  f"the bare subscriber {sum(pm.values())}{' (' + _per_topic(pm) + ')' if sum(pm.values()) else ''}")
            first.probe_missing = pm
            first.probe_recorder_lost = again.lost
            first.probe_busy_cores = again.busy_cores
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    first = next((min(t, key=lambda r: r.lost) for t in levels if t[-1].lost), None)
    clean = [t[-1] for t in levels if not t[-1].lost and t[-1].achieved >= 0.95 * t[-1].target_rate]
    if first is not None:
        clean = [r for r in clean if r.multiple < first.multiple]
    lossy_trials = sum(len(t) - 1 for t in levels if not t[-1].lost)
    retried = (f"; {lossy_trials} lossy trial(s) of levels that then passed, see above" if lossy_trials else "")
    if not clean:
        print(f"1  recorder throughput: loss already at {THROUGHPUT_TARGET:.0f}x in {args.trials} trial(s) -> target "
              f">= {THROUGHPUT_TARGET:.0f}x: NOT MET" + (f"; {_attribution(first)}" if first else ""))
        return
    best = clean[-1]
    bound = "at least " if capped and first is None else ""
    if first is not None:
        deep_ok = [t[-1] for t in levels if not any(
            v and graph.topics[k].qos.depth >= deepest for r in t for k, v in r.missing.items())]
        where = (f"; loss from {first.multiple:.0f}x ({first.achieved:.0f} msg/s published), on "
                 f"{_per_topic(first.missing)}: {_attribution(first)}")
        if deep_ok and deep_ok[-1].multiple > best.multiple:
            where += (f"; the KEEP_LAST {deepest} topics lost nothing up to {deep_ok[-1].multiple:.0f}x "
                      f"({deep_ok[-1].achieved:.0f} msg/s)")
    elif capped:
        where = "; the publisher could not go faster, so the recorder's limit is higher"
    else:
        where = f"; no loss up to --max-multiple {args.max_multiple:.0f}x"
    met = "MET" if best.multiple >= THROUGHPUT_TARGET else "NOT MET"
    print(f"1  recorder throughput, sustained without loss: {bound}{best.achieved:.0f} msg/s = {bound}"
          f"{best.achieved / base:.0f}x the graph's normal {base:.0f} msg/s (target >= {THROUGHPUT_TARGET:.0f}x: {met})"
          f"{where}{retried}")


def _level_line(r: LevelResult, trial: int, trials: int) -> str:
    lost = (f"LOST {r.lost} ({_per_topic(r.missing)}; their messages published a median {1e3 * r.lost_late_s:.1f} ms "
            "late)" if r.lost else "none lost")
    return (f"{r.multiple:5.0f}x{f' trial {trial}' if trials > 1 else ''}: target {r.target_rate:6.0f} msg/s, published "
            f"{r.published} in {r.publish_s:.2f} s = {r.achieved:6.0f} msg/s (publisher {100 * r.publisher_cpu:.0f}% of a "
            f"core, late p99 {1e3 * r.late_p99_s:.1f} ms, max {1e3 * r.late_max_s:.1f} ms); recorder "
            f"{100 * r.recorder_cpu:.0f}% of a core, busy {r.drain_s:.1f} s after; other processes {r.others_cpu:.1f} "
            f"cores; bag {r.recorded}: {lost}" + (f", {r.duplicates} duplicates" if r.duplicates else ""))


def qos_note(graph: GraphConfig) -> str:
    """The graph's QoS profiles and their topics, e.g. ``/clock reliable KEEP_LAST 10``."""
    groups: dict[QosSpec, list[str]] = {}
    for t in graph.topics.values():
        groups.setdefault(t.qos, []).append(t.name)
    return ", ".join(f"{names[0] if len(names) == 1 else f'{len(names)} topics'} {q.reliability} {q.durability} "
                     f"KEEP_LAST {q.depth}" for q, names in groups.items())


def _per_topic(missing: dict[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in missing.items() if v)


def _attribution(r: LevelResult) -> str:
    """Whose loss it is: the recorder's reader queues (the transport delivered the messages) or the
    transport's (the publisher's writer history dropped them before delivery)."""
    burst = ""
    if r.lost_late_s > 2 * r.late_p99_s and r.lost_late_s > 0.005:
        burst = (f"; the lost ones were published a median {1e3 * r.lost_late_s:.0f} ms behind schedule, i.e. in a "
                 "catch-up burst after this process was held up")
    if r.probe_missing is not None:
        if sum(r.probe_missing.values()) == 0:
            return ("a bare subscriber with a deep reader queue got every message while the recorder lost "
                    f"{r.probe_recorder_lost}: the transport delivered them and the recorder's reader queue overflowed "
                    f"(KEEP_LAST: its callbacks fell behind by more than the queue's depth){burst}")
        lost = sum(r.probe_missing.values())
        share = ("all the transport's" if lost >= r.probe_recorder_lost else
                 f"{lost} the transport's, the other {r.probe_recorder_lost - lost} the recorder's reader queue's")
        starved = ""
        if r.probe_busy_cores >= 0.9 * (os.cpu_count() or 1):
            starved = (f"; but in that run the machine was saturated ({r.probe_busy_cores:.1f} of {os.cpu_count()} cores "
                       "busy), so the receiving processes' DDS threads starved as well")
        return (f"a bare subscriber with a deep reader queue lost {lost} where the recorder lost "
                f"{r.probe_recorder_lost}: {share} (the transport's: not delivered, and no longer in the publisher's "
                f"KEEP_LAST writer history to be sent again){starved}{burst}")
    if r.recorder_cpu > 0.85 or r.drain_s > 0.2:
        return (f"the recorder's (it used {100 * r.recorder_cpu:.0f}% of a core and was busy {r.drain_s:.1f} s "
                f"after the last message: its reader queues overflowed){burst}")
    return f"unattributed (run without --no-probe to tell){burst}"


# --------------------------------------------------------------------------------------------- #
# 2. ./dp view on a 30-min run


def thirty_min_bag(out: Path, env: dict[str, str], regen: bool) -> tuple[Path, str]:
    duration = RAMP_S + 30 * 60.0
    run = out / "run30"
    bag = run / "bag" / "bag_0.mcap"
    summary = run / "summary.json"
    if not regen and bag.is_file() and summary.is_file():
        if json.loads(summary.read_text()).get("duration_s") == duration:
            return bag, "cached"
    if run.exists():
        shutil.rmtree(run)
    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "dp_nodes.launch.runner", "test29", "--duration", repr(duration),
                           "--out", str(run), "--quiet"], env=env, capture_output=True, text=True)
    if proc.returncode not in (0, 1):
        sys.exit(f"bag_io: the 30-min graph run failed ({proc.returncode}):\n{proc.stderr}")
    return bag, f"made now through the node graph (lockstep) in {time.monotonic() - t0:.0f} s"


def _children_cpu_s() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def view_time(args: argparse.Namespace, env: dict[str, str]) -> None:
    bag, how = thirty_min_bag(args.out, env, args.regen)
    n = sum(topic_counts(bag).values())
    rrd = args.out / "view.rrd"
    walls, others = [], []
    for _ in range(3):
        t0, busy0, own0 = time.perf_counter(), machine_busy_s(), _children_cpu_s()
        proc = subprocess.run([str(REPO / "dp"), "view", str(bag), "--save", str(rrd)], env=env, capture_output=True,
                              text=True, cwd=REPO)
        walls.append(time.perf_counter() - t0)
        others.append(max((machine_busy_s() - busy0 - (_children_cpu_s() - own0)) / walls[-1], 0.0))
        if proc.returncode != 0:
            sys.exit(f"bag_io: ./dp view failed ({proc.returncode}):\n{proc.stderr}")
    line = proc.stdout.strip().splitlines()[-1]
    starts = []
    for _ in range(3):  # what of it is ./dp's check, Python's start and the imports
        t0 = time.perf_counter()
        subprocess.run([str(REPO / "dp"), "python", "-c", "import dp_nodes.view.cli"], env=env, check=True, cwd=REPO)
        starts.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    from dp_nodes.view.cli import build_recording  # rerun's import, once, apart

    t_import = time.perf_counter() - t0
    fns, fn_others = [], []
    for _ in range(3):
        t0, busy0, own0 = time.perf_counter(), machine_busy_s(), time.process_time()
        build_recording(bag, rrd)
        fns.append(time.perf_counter() - t0)
        fn_others.append(max((machine_busy_s() - busy0 - (time.process_time() - own0)) / fns[-1], 0.0))
    met = "MET" if min(walls) <= VIEW_TARGET_S else "NOT MET"
    print(f"2  ./dp view on a 30-min run: bag {bag.relative_to(REPO)} ({bag.stat().st_size / 2**20:.1f} MiB, {n} messages, "
          f"{how}); {line.removeprefix('dp view: ')}, {rrd.stat().st_size / 2**20:.1f} MiB")
    print(f"2  ./dp view --save, wall time as a user sees it, best of 3: {min(walls):.2f} s "
          f"(runs {', '.join(f'{w:.2f}' for w in walls)}; other processes {others[walls.index(min(walls))]:.1f} cores "
          f"meanwhile) (target <= {VIEW_TARGET_S:.0f} s: {met}), of which start-up (./dp, Python, imports) "
          f"{min(starts):.2f} s; build_recording alone: {min(fns):.2f} s (runs {', '.join(f'{w:.2f}' for w in fns)}; "
          f"other processes {fn_others[fns.index(min(fns))]:.1f} cores; importing dp_nodes.view.cli/rerun {t_import:.2f} s once)")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=3.0, help="wall time of publishing per rate level [s]")
    p.add_argument("--max-multiple", type=float, default=1280.0, help="the highest level tried [x the normal rate]")
    p.add_argument("--trials", type=int, default=3,
                   help="tries per level: a level passes when one trial loses nothing (each is printed)")
    p.add_argument("--no-probe", dest="probe", action="store_false",
                   help="do not rerun the first lossy level with a bare subscriber to say whose loss it is")
    p.add_argument("--stop-at-loss", dest="past_loss", action="store_false",
                   help="stop at the first lossy level (default: go on while only the shallow /clock queue loses)")
    p.add_argument("--recorder-nice", type=int, default=None,
                   help="diagnostic: renice the recorder's threads to this (default: its own niceness, 10)")
    p.add_argument("--regen", action="store_true", help="make the 30-min bag again")
    p.add_argument("--skip", choices=("throughput", "view"), default=None)
    p.add_argument("--domain-id", type=int, default=72)
    p.add_argument("--graph", type=Path, default=REPO / "dp_nodes" / "dp_nodes" / "config" / "graph.yaml")
    p.add_argument("--out", type=Path, default=REPO / "out" / "bench" / "bag_io")
    p.add_argument("--probe-out", dest="probe_out", type=Path, default=None, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.probe_out is not None:
        sys.exit(probe_main(args.probe_out, args.graph))
    # this process publishes too: loopback only, the bench's own domain
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    env = child_env(dict(os.environ), domain_id=args.domain_id)
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env.setdefault("OMP_NUM_THREADS", "1")
    args.out.mkdir(parents=True, exist_ok=True)
    sys.stdout.reconfigure(line_buffering=True)  # type: ignore[union-attr]  # each line as it comes, even to a file
    print("machine:", machine("the recorder and this publisher share them"))
    if args.skip != "throughput":
        throughput(args, env)
    if args.skip != "view":
        view_time(args, env)


if __name__ == "__main__":
    main()
