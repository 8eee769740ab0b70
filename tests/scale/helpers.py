"""Over-approximators for the distributed tests (module level, so worker processes import them)."""

from __future__ import annotations

import os

from redax.abstraction.overapprox import Empirical


class KillsItsWorkerOnce(Empirical):
    """`Empirical`, except that the first call anywhere (marked by creating `marker`) kills the
    worker process running it, as a crashed or pre-empted machine would."""

    def __init__(self, marker: str, **kw) -> None:
        super().__init__(**kw)
        self.marker = marker

    def bounds(self, system, lo, hi, u, period, seed):
        try:
            fd = os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            return super().bounds(system, lo, hi, u, period, seed)
        os.close(fd)
        os._exit(17)

    def __repr__(self) -> str:
        return super().__repr__()


class Counting(Empirical):
    """`Empirical` that counts its calls (in-process only) and stops the run with
    KeyboardInterrupt at call `stop_at`."""

    def __init__(self, stop_at: int | None = None, **kw) -> None:
        super().__init__(**kw)
        self.calls, self.stop_at = 0, stop_at

    def bounds(self, system, lo, hi, u, period, seed):
        self.calls += 1
        if self.calls == self.stop_at:
            raise KeyboardInterrupt
        return super().bounds(system, lo, hi, u, period, seed)
