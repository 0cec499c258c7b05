"""``./dp panel RUN_DIR [--port PORT]``: the operator panel attached to a run going on (started by
``./dp run`` elsewhere), on http://127.0.0.1:PORT/. The run's ``ros.json`` says where its nodes
meet (ROS_DOMAIN_ID, the graph); its ``scenario.yaml`` which vessel they drive. The panel is a node
of no run: nothing waits for it, and ending it (Ctrl-C) changes nothing else. ``./dp run … --panel``
starts it with the run instead."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from .ros_env import child_env


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="dp panel", description="the operator panel of a running ./dp run")
    p.add_argument("run_dir", type=Path, help="the run's directory (./dp run --out, default out/runs/<scenario>)")
    p.add_argument("--port", type=int, default=0, help="HTTP port on 127.0.0.1 (default: a free one, printed)")
    args = p.parse_args(argv)
    ros, scenario = args.run_dir / "ros.json", args.run_dir / "scenario.yaml"
    for f in (ros, scenario):
        if not f.is_file():
            print(f"dp panel: {f}: missing; is {args.run_dir} the directory of a ./dp run?", file=sys.stderr)
            return 2
    try:
        meet = json.loads(ros.read_text(encoding="utf-8"))
        domain = int(meet["ROS_DOMAIN_ID"])
    except (ValueError, KeyError, TypeError) as exc:
        print(f"dp panel: {ros}: ROS_DOMAIN_ID = {exc}: not a domain number", file=sys.stderr)
        return 2
    env = child_env(dict(os.environ), domain_id=domain)
    cmd = [sys.executable, "-m", "dp_nodes.nodes.panel_node", "--scenario", str(scenario), "--graph", meet["graph"],
           "--mode", meet.get("mode", "realtime"), "--run-nodes", "panel", "--panel-port", str(args.port)]
    print(f"dp panel: attaching to the run in {args.run_dir} (ROS_DOMAIN_ID {domain}); Ctrl-C ends the panel only",
          file=sys.stderr)
    os.execve(sys.executable, cmd, env)
    return 0  # not reached


if __name__ == "__main__":
    sys.exit(main())
