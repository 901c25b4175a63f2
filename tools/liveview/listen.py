"""An LCM subscription handled by a thread of its own, for the live views (liveplot, replay
--follow): the caller's loop draws while the thread keeps the socket drained."""
from __future__ import annotations

import threading
from typing import Callable


class Listener:
    def __init__(self, url: str, channel: str, handler: Callable[[str, bytes], None]):
        import lcm
        self.lc = lcm.LCM(url)
        self.lc.subscribe(channel, handler)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            self.lc.handle_timeout(50)

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
