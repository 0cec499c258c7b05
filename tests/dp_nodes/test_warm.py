"""The warm parent the runner forks its nodes from (dp_nodes.launch.warm): it stays ROS-free and
single-threaded, it has imported every pure module the graph's nodes need (else a child would
import it again and the fork would be for nothing), and a forked child runs a module's ``main`` as
``python -m`` would — own session, own log, the given environment, main's exit code.

Each check runs in a fresh interpreter: the pytest process has imported half the project and may
hold threads, so neither what is in ``sys.modules`` nor a fork from it would say anything."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

from dp_nodes.config.graph import NODE_NAMES

#: Not in a default run's graph: the Rerun view and the panel (they load rerun and pyarrow).
OPTIONAL_NODES = ("rerun", "panel")
PURE_TOPS = ("numpy", "scipy", "osqp", "yaml", "mcap", "static_tool", "sim_plant")


def _python(code: str, env: dict[str, str] | None = None) -> str:
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                         env=env, check=False, timeout=120)
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


def test_warm_up_is_ros_free_single_threaded_and_complete() -> None:
    nodes = [n for n in NODE_NAMES if n not in OPTIONAL_NODES]
    result = json.loads(_python(f"""
        import importlib, json, os, sys
        from dp_nodes.launch.warm import warm_up
        why = warm_up()
        ros = sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rpyutils') or m.split('.')[0].endswith('_msgs'))
        threads = len(os.listdir('/proc/self/task'))
        before = set(sys.modules)
        for name in {nodes!r}:
            importlib.import_module(f'dp_nodes.nodes.{{name}}_node')
        new = sorted(set(sys.modules) - before)
        again = [m for m in new if m.split('.')[0] in {PURE_TOPS!r}
                 or (m.startswith('dp_nodes.') and not m.startswith('dp_nodes.nodes'))]
        print(json.dumps(dict(why=why, ros=ros, threads=threads, again=again, rclpy='rclpy' in new)))
    """))
    assert result["why"] is None
    assert result["ros"] == [] and result["threads"] == 1
    assert result["rclpy"], "the node imports did not import rclpy: the check below saw nothing"
    assert result["again"] == [], f"the nodes import these themselves; add them to WARM_MODULES: {result['again']}"


def test_warm_up_refuses_a_parent_with_ros() -> None:
    why = _python("""
        from dp_nodes.launch.warm import warm_up
        print(warm_up(('rclpy',)))
    """)
    assert "rclpy" in why


def test_can_fork_only_where_a_fork_is_the_child() -> None:
    result = json.loads(_python("""
        import json, os, sys
        from dp_nodes.launch.warm import START_ENV, can_fork
        same = dict(os.environ, PYTHONPATH=os.pathsep.join(reversed(sys.path)))
        other = dict(os.environ, PYTHONPATH='/nowhere/site-packages')
        ld = dict(os.environ, LD_LIBRARY_PATH='/nowhere/lib')
        os.environ[START_ENV] = 'exec'
        asked = can_fork(same)
        del os.environ[START_ENV]
        print(json.dumps([can_fork(same), can_fork(other), can_fork(ld), asked]))
    """))
    same, other, ld, asked = result
    assert same is None
    assert "PYTHONPATH" in other and "LD_LIBRARY_PATH" in ld
    assert "exec" in asked


def test_forked_child_runs_main_with_its_log_env_and_exit_code(tmp_path: Path) -> None:
    (tmp_path / "fake_node.py").write_text(textwrap.dedent("""
        import os, signal, sys
        def main(argv):
            print('argv', argv[1:], 'env', os.environ.get('DP_FAKE'), 'same session', os.getsid(0) == os.getpid())
            print('to stderr', file=sys.stderr)
            print('sigterm default', signal.getsignal(signal.SIGTERM) == signal.SIG_DFL)
            print('cmdline', open('/proc/self/cmdline', 'rb').read().rstrip(b'\\0').decode())
            print('comm', open('/proc/self/comm').read().strip())
            return int(argv[1])
    """), encoding="utf-8")
    out = json.loads(_python(f"""
        import json, os, signal, sys
        sys.path.insert(0, {str(tmp_path)!r})
        from dp_nodes.launch.warm import fork_node
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        env = dict(os.environ, DP_FAKE='child')
        log = {str(tmp_path / 'node.log')!r}
        p = fork_node('fake_node', ['fake_node', '3'], log, env)
        code = p.wait()
        p.send_signal(signal.SIGTERM)  # exited and reaped: no signal to whatever has the PID now
        q = fork_node('fake_node', ['fake_node', 'x'], log + '.2', env)
        print(json.dumps(dict(code=code, poll=p.poll(), bad=q.wait(), env=os.environ.get('DP_FAKE'))))
    """))
    assert out["code"] == 3 and out["poll"] == 3
    assert out["bad"] == 2, "a child whose main raised must exit 2, never return into the runner"
    assert out["env"] is None, "the child's environment leaked into the parent"
    log = (tmp_path / "node.log").read_text(encoding="utf-8")
    assert "argv ['3'] env child same session True" in log
    assert "to stderr" in log and "sigterm default True" in log
    assert f"cmdline {sys.executable} -m fake_node 3\n" in log and "comm fake_node\n" in log, log
    assert "ValueError" in (tmp_path / "node.log.2").read_text(encoding="utf-8")
