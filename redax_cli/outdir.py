"""One run owns its output folder, and a reader never sees a mixed set of files in it.

`OutputFolder(out)` holds an exclusive `flock` on `.<out>.lock` beside the folder (the kernel
drops it when the process dies, even by kill -9; the file names the holder's pid and command
line, so a second run into the same folder is refused with that name). The run writes its
files into `.<out>.staging-<pid>/`, also beside the folder, so nothing temporary ever lives in
`--out`; `publish` then removes the previous run's `summary.json` (the mark of a complete set),
moves the new files in, and moves `summary.json` in last. Staging folders and temporary files
of dead processes are removed when the next run starts.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import shutil
import sys
import time

from redax.errors import RunFolderError
from redax.files.persist import process_alive, remove_stale_temporaries

SUMMARY = "summary.json"
RESULTS = (SUMMARY, "controller.redax", "checkpoint.redax", "checkpoint.redax.samples.npz",
           "winning_set.png", "trajectories.png", "trace.png", "landings.png", "attitude.png",
           "landing.gif")
"""Every file a program writes into its folder; `publish` removes those a run did not write."""


class OutputFolder:
    """Exclusive use of the folder `out` for one run (a context manager)."""

    def __init__(self, out: str) -> None:
        self.out = os.path.abspath(out)
        parent, name = os.path.split(self.out)
        self.parent, self.name = parent, name
        self.lock_path = os.path.join(parent, f".{name}.lock")
        self.staging = os.path.join(parent, f".{name}.staging-{os.getpid()}")
        self._fd: int | None = None

    def __enter__(self) -> OutputFolder:
        if os.path.exists(self.out) and not os.path.isdir(self.out):
            raise RunFolderError(f"--out {self.out!r} exists and is not a folder")
        os.makedirs(self.parent, exist_ok=True)
        fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _read_holder(fd)
            os.close(fd)
            raise RunFolderError(
                f"--out {self.out!r} is in use by another run: process {holder.get('pid', '?')}"
                f" ({holder.get('command', 'unknown command')}, started "
                f"{holder.get('started', '?')}); wait for it to finish or choose another --out"
            ) from None
        self._fd = fd
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps({"pid": os.getpid(), "command": " ".join(sys.argv),
                                 "started": time.strftime("%Y-%m-%d %H:%M:%S")}).encode())
        self._clean_stale()
        os.makedirs(self.staging)
        return self

    def path(self, name: str) -> str:
        """Where the run writes its file `name` (in the staging folder, until `publish`)."""
        return os.path.join(self.staging, name)

    def final(self, name: str) -> str:
        """Where the file `name` lies once published."""
        return os.path.join(self.out, name)

    def publish(self) -> list[str]:
        """Move the staged files into the folder, `summary.json` last; returns their paths."""
        os.makedirs(self.out, exist_ok=True)
        staged = sorted(os.listdir(self.staging), key=lambda n: (n == SUMMARY, n))
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.final(SUMMARY))
        for name in RESULTS:
            if name not in staged:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(self.final(name))
        for name in staged:
            os.replace(self.path(name), self.final(name))
        return [self.final(n) for n in staged]

    def __exit__(self, *exc: object) -> None:
        shutil.rmtree(self.staging, ignore_errors=True)
        if self._fd is not None:
            os.ftruncate(self._fd, 0)
            os.close(self._fd)  # releases the flock; the file stays (unlinking it would race)
            self._fd = None

    def _clean_stale(self) -> None:
        """Staging folders of dead runs beside the folder, temporaries of dead ones in it."""
        pattern = re.compile(re.escape(f".{self.name}.staging-") + r"(\d+)")
        for entry in os.listdir(self.parent):
            m = pattern.fullmatch(entry)
            if m and not process_alive(int(m.group(1))):
                shutil.rmtree(os.path.join(self.parent, entry), ignore_errors=True)
        if os.path.isdir(self.out):
            remove_stale_temporaries(self.out)


def _read_holder(fd: int) -> dict[str, object]:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        return json.loads(os.read(fd, 65536).decode() or "{}")
    except (OSError, ValueError):
        return {}
