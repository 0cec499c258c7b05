"""``./dp view BAG_OR_RUN_DIR [--save out.rrd] [--web]``: a run as a Rerun recording with a blueprint.

Layout: the footprint (tank x–y seen from above, with the reference and the DNV radius circle),
the heading against its ±limit, per-thruster rpm and azimuth (command vs actual), control force vs
allocated force, observer estimate vs measurement, environment (wave elevation, current),
allocation feasibility and solve time, and the live DNV indicators of the DP status. Everything is
on the ``sim_time`` timeline (the message stamps). Reads the bag without ROS (mcap +
mcap-ros2-support) and logs column-wise, so a 30-min run converts in seconds.

What the recording holds (entities, series, blueprint, messages → samples) is defined in
:mod:`dp_nodes.view.rerun_log`, which the live rerun node (``./dp run … --rerun``) uses too.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rerun as rr
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from static_tool.errors import InputError

from ..bags.read import BagError, bag_of, scenario_of_bag
from ..config.graph import load_graph
from ..config.sections import evaluation_limits
from .rerun_log import APP_ID, REQUIRED_KEYS, TOPIC_KEYS, RunFrames, blueprint


def limits_of_bag(bag: Path) -> tuple[float, float]:
    """(radius limit [m], heading limit [deg]) of the run in ``bag``: its scenario's (the MCAP
    metadata record ``dp_run``), the model-scale defaults when the bag has none (a stand bag)."""
    try:
        raw = scenario_of_bag(bag)
    except BagError:
        raw = None
    try:
        return evaluation_limits(raw, f"{bag} (dp_run scenario)")
    except InputError as exc:
        raise BagError(str(exc)) from exc


def build_recording(bag: Path, rrd: Path, *, radius_limit_m: float | None = None,
                    heading_limit_deg: float | None = None) -> dict[str, int]:
    """Write ``rrd`` from ``bag``; returns the number of samples logged per entity. The limits drawn
    are the run's (:func:`limits_of_bag`) unless given."""
    if radius_limit_m is None or heading_limit_deg is None:
        radius_m, heading_deg = limits_of_bag(bag)
        radius_limit_m = radius_m if radius_limit_m is None else radius_limit_m
        heading_limit_deg = heading_deg if heading_limit_deg is None else heading_limit_deg
    graph = load_graph()
    key_of = {graph.topic(k).name: k for k in TOPIC_KEYS}
    rec = rr.RecordingStream(APP_ID, recording_id=str(bag.resolve()))
    rec.set_log_time_enabled(False)
    frames = RunFrames(rec, radius_limit_m=radius_limit_m, heading_limit_deg=heading_limit_deg)
    try:
        fh = open(bag, "rb")
    except OSError as exc:
        raise BagError(f"{bag}: cannot open the bag ({exc.strerror})") from exc
    with fh:
        # file order, not log-time order: RunFrames pairs by stamp, so the reader need not sort
        reader = make_reader(fh)
        factory = DecoderFactory()
        decoders: dict[int, Callable[[bytes], Any]] = {}
        for schema, channel, message in reader.iter_messages(topics=list(key_of), log_time_order=False):
            key = key_of[channel.topic]
            if not frames.wants(key):  # decoding is most of the time: only what makes a sample
                frames.skip(key)
                continue
            decode = decoders.get(channel.id)
            if decode is None:
                found = factory.decoder_for(channel.message_encoding, schema)
                if found is None:
                    raise BagError(f"{bag}: cannot decode {channel.topic} ({channel.message_encoding})")
                decode = decoders[channel.id] = found
            frames.feed(key, decode(message.data))
    empty = [graph.topic(k).name for k in REQUIRED_KEYS if not frames.seen.get(k)]
    if empty:
        raise BagError(f"{bag}: no messages on {', '.join(empty)} (the bag lacks topics this needs)")
    frames.finish()
    rrd.parent.mkdir(parents=True, exist_ok=True)
    rec.save(str(rrd), default_blueprint=blueprint(frames.names or [], frames.footprint_bounds()))
    rec.flush()
    rec.disconnect()
    return dict(frames.counts)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="dp view", description="a run as a Rerun recording (with its blueprint)")
    p.add_argument("run", type=Path, help="a bag (.mcap) or a run directory")
    p.add_argument("--save", type=Path, default=None, help="the .rrd to write (default: next to the bag, run.rrd)")
    p.add_argument("--web", action="store_true", help="serve Rerun's web viewer on 127.0.0.1 only")
    p.add_argument("--web-port", type=int, default=19090)
    args = p.parse_args(argv)
    try:
        bag = bag_of(args.run)
        rrd = args.save or bag.parent.parent / "run.rrd"
        counts = build_recording(bag, rrd)
    except (BagError, OSError) as exc:
        print(f"dp view: {exc}", file=sys.stderr)
        return 2
    print(f"dp view: {rrd} ({len(counts)} entities, {sum(counts.values())} samples)")
    if args.web:
        # the CLI binds where it is told; the Python servers would bind 0.0.0.0
        cmd = [str(Path(sys.executable).with_name("rerun")), "--web-viewer", "--bind", "127.0.0.1",
               "--web-viewer-port", str(args.web_port), str(rrd)]
        print(f"dp view: web viewer on http://127.0.0.1:{args.web_port}/ (Ctrl-C ends it)")
        return subprocess.call(cmd)
    return 0


if __name__ == "__main__":
    sys.exit(main())
