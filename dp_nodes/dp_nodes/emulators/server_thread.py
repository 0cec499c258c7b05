"""An asyncio server in a thread of its own, as both emulators run: :meth:`ServerThread.start`
returns once it listens, :meth:`~ServerThread.stop` ends it and every task it started."""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Awaitable, Callable
from typing import TypeVar

T = TypeVar("T", bound="ServerThread")
#: How long start() waits for the server to listen [s]
START_TIMEOUT_S = 10.0


class ServerThread:
    """Subclasses open their server in :meth:`_open` (on the thread's loop; they set ``_port``
    when it was 0) and return the coroutine function that closes it."""

    thread_name = "server"

    def __init__(self, port: int) -> None:
        self._port = port
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._run, name=self.thread_name, daemon=True)
        self._started = threading.Event()

    async def _open(self) -> Callable[[], Awaitable[None]]:
        raise NotImplementedError

    @property
    def port(self) -> int:
        return self._port

    def start(self: T) -> T:
        self._thread.start()
        if not self._started.wait(START_TIMEOUT_S):
            raise RuntimeError(f"the {self.thread_name} did not start")
        return self

    def stop(self) -> None:
        if self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(5.0)

    def __enter__(self: T) -> T:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        close = self._loop.run_until_complete(self._open())
        self._started.set()
        try:
            self._loop.run_forever()
        finally:
            self._loop.run_until_complete(close())
            pending = [t for t in asyncio.all_tasks(self._loop) if not t.done()]
            for t in pending:
                t.cancel()
            self._loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
            self._loop.close()
