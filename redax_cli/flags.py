"""Argument types for the programs' flags: each refuses a bad value with an argparse error
(usage line, the flag, the value and what it must be; exit code 2) instead of a traceback."""

from __future__ import annotations

import argparse
import math
import os
from collections.abc import Callable


def whole(minimum: int, maximum: int | None = None) -> Callable[[str], int]:
    """A whole number in minimum..maximum."""
    span = f">= {minimum}" if maximum is None else f"in {minimum}..{maximum}"

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number {span}, got {text!r}"
                                             ) from None
        if value < minimum or (maximum is not None and value > maximum):
            raise argparse.ArgumentTypeError(f"must be a whole number {span}, got {value}")
        return value

    parse.__name__ = "whole number"
    return parse


def real(low: float = -math.inf, high: float = math.inf, *, open_low: bool = False,
         open_high: bool = False) -> Callable[[str], float]:
    """A finite number in the interval low..high (ends excluded where `open_*`)."""
    span = (f"{'(' if open_low else '['}{low}, {high}{')' if open_high else ']'}"
            .replace("-inf", "-∞").replace("inf", "∞"))

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        inside = (math.isfinite(value) and (low < value if open_low else low <= value)
                  and (value < high if open_high else value <= high))
        if not inside:
            raise argparse.ArgumentTypeError(f"must be a finite number in {span}, got {text}")
        return value

    parse.__name__ = "number"
    return parse


def out_folder(text: str) -> str:
    """An output folder: a directory or a path that does not exist yet (not a file)."""
    if os.path.exists(text) and not os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a folder")
    return text


def new_file(text: str) -> str:
    """A file to write: its folder must exist (checked before any work is done)."""
    parent = os.path.dirname(os.path.abspath(text))
    if not os.path.isdir(parent):
        raise argparse.ArgumentTypeError(f"the folder {parent!r} of {text!r} does not exist")
    return not_a_folder(text)


def not_a_folder(text: str) -> str:
    """A file to write, in a folder made where missing: refuse a path that is a folder."""
    if os.path.isdir(text):
        raise argparse.ArgumentTypeError(f"{text!r} is a folder, not a file")
    return text
