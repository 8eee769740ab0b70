"""Progress bars that read well on a terminal and in a log file.

On a terminal a bar redraws itself in place (tqdm's carriage returns). Written to a file or a
pipe, where every carriage return would pile the updates of all bars into one endless line,
each update becomes a line of its own, at most one every `LOG_INTERVAL` seconds per bar.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import TYPE_CHECKING, TextIO, TypeVar

if TYPE_CHECKING:
    from tqdm import tqdm

T = TypeVar("T")

LOG_INTERVAL = 10.0
"""Seconds between two lines of one bar in a log file."""


class LogLines:
    """A text stream for tqdm that ends every update with a newline instead of starting it
    with a carriage return."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream

    def write(self, text: str) -> int:
        line = text.replace("\r", "").rstrip("\n")
        if line.strip():
            self.stream.write(line + "\n")
        return len(text)

    def flush(self) -> None:
        self.stream.flush()


def progress_bar(iterable: Iterable[T] | None = None, **options: object) -> tqdm:
    """`tqdm(iterable, **options)` on stderr: in place on a terminal, one line per update
    (every `LOG_INTERVAL` s at most) in a log file."""
    from tqdm.auto import tqdm  # here: tqdm pulls asyncio and importlib.metadata

    stream = sys.stderr
    if not (hasattr(stream, "isatty") and stream.isatty()) and not options.get("disable"):
        options = {"file": LogLines(stream), "mininterval": LOG_INTERVAL, "ascii": True,
                   "ncols": 100, **options}
    return tqdm(iterable, **options)
