"""Fields of the JSON that redax files hold, narrowed to the type their readers expect: each
helper returns its value as that type or raises `PersistError` naming the field."""

from __future__ import annotations

from redax.core.types import JSON, JSONObject
from redax.errors import PersistError


def json_object(value: JSON, what: str = "value") -> JSONObject:
    """`value` (read from a file) as a JSON object, or `PersistError` naming `what`."""
    if not isinstance(value, dict):
        raise PersistError(f"{what} must be a JSON object, got {type(value).__name__}")
    return value


def json_list(value: JSON, what: str = "value") -> list[JSON]:
    """`value` (read from a file) as a JSON array, or `PersistError` naming `what`."""
    if not isinstance(value, list):
        raise PersistError(f"{what} must be a JSON array, got {type(value).__name__}")
    return value


def json_str(value: JSON, what: str = "value") -> str:
    """`value` (read from a file) as a string, or `PersistError` naming `what`."""
    if not isinstance(value, str):
        raise PersistError(f"{what} must be a string, got {type(value).__name__}")
    return value


def json_strings(value: JSON, what: str = "value") -> list[str]:
    """`value` (read from a file) as a list of strings, or `PersistError` naming `what`."""
    return [json_str(v, what) for v in json_list(value, what)]


def json_int(value: JSON, what: str = "value") -> int:
    """`int(value)` of a number (or numeric string) read from a file, or `PersistError`."""
    if not isinstance(value, int | float | str):
        raise PersistError(f"{what} must be a number, got {type(value).__name__}")
    return int(value)


def json_ints(value: JSON, what: str = "value") -> dict[str, int]:
    """A JSON object of numbers (e.g. precisions) as `{name: int}`, or `PersistError`."""
    return {k: json_int(v, what) for k, v in json_object(value, what).items()}


def json_float(value: JSON, what: str = "value") -> float:
    """`float(value)` of a number (or numeric string) read from a file, or `PersistError`."""
    if not isinstance(value, int | float | str):
        raise PersistError(f"{what} must be a number, got {type(value).__name__}")
    return float(value)
