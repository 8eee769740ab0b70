"""What the interface operators read of an interface: the `Relation` protocol.

`redax.core.ops` is written against this protocol, so that `Interface` (whose `>>`, `*`, `|`
and `<=` are those operators) and the operators do not import each other. Each operator
returns an object of its operand's own class, built with `from_checked`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Protocol, Self

from redax.core.bdd import Manager, Node
from redax.core.spaces import Space
from redax.core.types import JSON, JSONObject


class Relation(Protocol):
    """A predicate `pred` over the bits of `inputs` and `outputs` at precisions `prec`."""

    mgr: Manager
    inputs: dict[str, Space]
    outputs: dict[str, Space]
    pred: Node
    prec: dict[str, int]
    meta: JSONObject

    @property
    def vars(self) -> dict[str, Space]: ...

    @property
    def is_sink(self) -> bool: ...

    @property
    def input_bits(self) -> list[str]: ...

    def bits_of(self, names: Iterable[str]) -> list[str]: ...

    @classmethod
    def from_checked(cls, mgr: Manager, inputs: Mapping[str, Space],
                     outputs: Mapping[str, Space], pred: Node, prec: Mapping[str, int],
                     meta: Mapping[str, JSON] | None = None) -> Self: ...
