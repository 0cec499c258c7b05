"""The operator panel's HTTP server: the page, its live state and its commands, on 127.0.0.1 only.

Routes (JSON in and out):

- ``GET /`` the page (``page.html``); ``GET /api/state`` the live snapshot;
  ``GET /api/spectrum?signal=NAME[&max_hz=F]`` a signal's amplitude spectrum;
- ``POST /api/COMMAND`` with a JSON object: the command goes to :class:`Commands` and the answer
  is ``{"accepted": bool, "message": str}`` (HTTP 200 either way: a refused command is an answer,
  not a transport error); an unknown command or a body that is not a JSON object is a 400.

Standard library only (``http.server``): the panel is one page for one operator on the same
machine, and nothing else is served.
"""

from __future__ import annotations

import json
import threading
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any, Protocol
from urllib.parse import parse_qs, urlparse

from ..config.jsonable import finite

PAGE = Path(__file__).with_name("page.html")
HOST = "127.0.0.1"


class Commands(Protocol):
    """What the server needs from the node behind it."""

    def state(self) -> dict: ...

    def spectrum(self, signal: str, max_hz: float | None) -> dict: ...

    def command(self, name: str, body: dict) -> tuple[bool, str]: ...


def _handler(target: Commands, page: bytes) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - the base class's name
            pass  # the page polls several times a second: no line per request

        def _send(self, code: int, body: bytes, kind: str) -> None:
            self.send_response(code)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def _json(self, code: int, obj: Any) -> None:
            self._send(code, json.dumps(finite(obj), allow_nan=False).encode(), "application/json")

        def do_GET(self) -> None:  # noqa: N802 - http.server's name
            url = urlparse(self.path)
            if url.path in ("/", "/index.html"):
                self._send(200, page, "text/html; charset=utf-8")
            elif url.path == "/api/state":
                self._json(200, target.state())
            elif url.path == "/api/spectrum":
                q = parse_qs(url.query)
                try:
                    max_hz = float(q["max_hz"][0]) if "max_hz" in q else None
                    self._json(200, target.spectrum(q.get("signal", [""])[0], max_hz))
                except (KeyError, ValueError) as exc:
                    self._json(400, {"error": str(exc)})
            else:
                self._json(404, {"error": f"no such page {url.path}"})

        def do_POST(self) -> None:  # noqa: N802
            url = urlparse(self.path)
            if not url.path.startswith("/api/"):
                self._json(404, {"error": f"no such command {url.path}"})
                return
            try:
                n = int(self.headers.get("Content-Length") or 0)
                body = json.loads(self.rfile.read(n) or b"{}")
                if not isinstance(body, dict):
                    raise ValueError("the body must be a JSON object")
                accepted, message = target.command(url.path[len("/api/"):], body)
            except (ValueError, KeyError, TypeError) as exc:
                self._json(400, {"accepted": False, "message": f"{type(exc).__name__}: {exc}"})
                return
            self._json(200, {"accepted": accepted, "message": message})

    return Handler


class PanelServer:
    """The HTTP server in a daemon thread, bound to 127.0.0.1:``port`` (0: a free port)."""

    def __init__(self, target: Commands, port: int, page: Path = PAGE) -> None:
        self.httpd = ThreadingHTTPServer((HOST, port), _handler(target, page.read_bytes()))
        self.httpd.daemon_threads = True
        self.port: int = self.httpd.server_address[1]
        self.url = f"http://{HOST}:{self.port}/"
        self._thread = threading.Thread(target=self.httpd.serve_forever, name="panel-http", daemon=True)

    def start(self) -> PanelServer:
        self._thread.start()
        return self

    def stop(self, then: Callable[[], None] | None = None) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
        if then is not None:
            then()
