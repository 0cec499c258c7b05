#!/usr/bin/env python3
"""Regenerate docs/test29_rerun.png: the Rerun recording of stand test 29 in Rerun's web viewer, in
the default layout that ``./dp view`` sends, with the time cursor at the end of the run.

What it needs:

* the project set up (``./dp setup``: ``.venv`` with rerun-sdk 0.41 and its ``rerun`` CLI);
* Debian's Chromium at /usr/bin/chromium (``apt-get install -y chromium``);
* a Python with Playwright to run this script, kept out of the project's venv, e.g.
  ``python3 -m venv /tmp/pw && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 /tmp/pw/bin/pip install playwright``.
  Playwright drives /usr/bin/chromium (``executable_path``); it never downloads a browser.

Run from anywhere::

    /tmp/pw/bin/python docs/make_screenshot.py            # bags/test29 -> docs/test29_rerun.png
    /tmp/pw/bin/python docs/make_screenshot.py --rrd run.rrd --out /tmp/x.png

Network: everything stays on 127.0.0.1. The Rerun web viewer (gRPC and HTTP) is started with
``--bind 127.0.0.1`` and the script checks with ``ss -ltn`` that nothing it started listens elsewhere.
Chromium runs headless with background networking off, every host name but localhost mapped to
"not found", and every request of the page to anything but 127.0.0.1/localhost aborted before it is
sent (the viewer page would otherwise ask Google Fonts, GitHub, app.rerun.io and Rerun's analytics);
the aborted URLs are printed. ``CI=1`` and a temporary HOME keep the rerun CLI's analytics off. The
processes it starts (``./dp view``, the rerun server, Chromium) are ended by their own ids at the end.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import quote, urlsplit

from playwright.sync_api import sync_playwright

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost, EXCLUDE 127.0.0.1"]
LOCAL_HOSTS = {"127.0.0.1", "localhost"}


def wait_listening(port: int, timeout: float) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        with socket.socket() as s:
            s.settimeout(0.5)
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.2)
    raise TimeoutError(f"nothing listens on 127.0.0.1:{port} after {timeout:.0f} s")


def check_loopback_only(ports: list[int]) -> None:
    """Every listening socket on these ports is bound to 127.0.0.1 (``ss -ltn``)."""
    if not shutil.which("ss"):
        print("make_screenshot: no ss here, bind address not re-checked", file=sys.stderr)
        return
    out = subprocess.run(["ss", "-ltnH"], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        local = line.split()[3]
        host, _, port = local.rpartition(":")
        if port.isdigit() and int(port) in ports and host != "127.0.0.1":
            raise RuntimeError(f"port {port} listens on {host}, not 127.0.0.1 only: {line}")


def stop(proc: subprocess.Popen) -> None:
    """End a process this script started (its own session: the rerun wrapper and its viewer binary)."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def screenshot(rrd: Path, out: Path, *, grpc_port: int, web_port: int, width: int, height: int, settle_s: float,
               env: dict[str, str], tmp: Path) -> list[str]:
    """Serve ``rrd`` on 127.0.0.1 and take the picture; returns the page's aborted (non-local) URLs."""
    rerun = REPO / ".venv" / "bin" / "rerun"
    server = subprocess.Popen([str(rerun), "--web-viewer", "--bind", "127.0.0.1", "--port", str(grpc_port),
                               "--web-viewer-port", str(web_port), str(rrd)],
                              env=env, stdout=open(tmp / "rerun.log", "wb"), stderr=subprocess.STDOUT,
                              start_new_session=True)
    blocked: list[str] = []
    try:
        wait_listening(grpc_port, 30)
        wait_listening(web_port, 30)
        check_loopback_only([grpc_port, web_port])
        proxy = f"rerun+http://127.0.0.1:{grpc_port}/proxy"
        url = f"http://127.0.0.1:{web_port}/?url={quote(proxy, safe='')}&persist=0"

        def route(r) -> None:
            parts = urlsplit(r.request.url)
            if parts.scheme in ("data", "blob") or parts.hostname in LOCAL_HOSTS:
                r.continue_()
            else:
                blocked.append(r.request.url)
                r.abort()

        with sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(
                str(tmp / "chromium-profile"), executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS,
                viewport={"width": width, "height": height}, service_workers="block")
            try:
                ctx.route("**/*", route)
                page = ctx.new_page()
                page.goto(url, wait_until="load")
                page.wait_for_selector("canvas", timeout=60_000)
                # The recording streams in from the gRPC server; wait until the picture stops changing
                # (the whole .rrd is in and the viewer has settled), then move the time cursor to the end
                # (End = "Go to end of timeline") and wait for a steady picture again.
                wait_steady(page, min_s=settle_s, timeout_s=120)
                page.mouse.move(width // 2, 5)  # no hover highlight over a view
                page.locator("canvas").first.focus()
                page.keyboard.press("End")
                wait_steady(page, min_s=3.0, timeout_s=60)
                out.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(out))
            finally:
                ctx.close()
    finally:
        stop(server)
    return blocked


def wait_steady(page, *, min_s: float, timeout_s: float) -> None:
    """Wait at least ``min_s``, then until two screenshots 1.5 s apart are identical."""
    time.sleep(min_s)
    end = time.monotonic() + timeout_s
    last = page.screenshot()
    while time.monotonic() < end:
        time.sleep(1.5)
        now = page.screenshot()
        if now == last:
            return
        last = now
    print("make_screenshot: the page never settled; taking the picture anyway", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bag", type=Path, default=REPO / "bags" / "test29", help="run directory or .mcap (default bags/test29)")
    ap.add_argument("--rrd", type=Path, default=None, help="use this .rrd instead of building one with ./dp view")
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "test29_rerun.png")
    ap.add_argument("--size", default="1600x1000", help="viewport WIDTHxHEIGHT (default 1600x1000)")
    ap.add_argument("--grpc-port", type=int, default=19877)
    ap.add_argument("--web-port", type=int, default=19091)
    ap.add_argument("--settle", type=float, default=8.0, help="seconds to give the viewer before checking it settled")
    args = ap.parse_args(argv)
    width, height = (int(v) for v in args.size.lower().split("x"))
    with tempfile.TemporaryDirectory(prefix="dp-shot-") as t:
        tmp = Path(t)
        (tmp / "home").mkdir()
        env = dict(os.environ, CI="1", HOME=str(tmp / "home"), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                   ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "71"))
        rrd = args.rrd
        if rrd is None:
            rrd = tmp / "run.rrd"
            subprocess.run([str(REPO / "dp"), "view", str(args.bag), "--save", str(rrd)], env=env, check=True, cwd=REPO)
        blocked = screenshot(rrd.resolve(), args.out.resolve(), grpc_port=args.grpc_port, web_port=args.web_port,
                             width=width, height=height, settle_s=args.settle, env=env, tmp=tmp)
    for u in sorted(set(blocked)):
        print(f"make_screenshot: blocked a non-local request of the viewer page: {u}")
    print(f"make_screenshot: wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
