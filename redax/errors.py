"""The exceptions redax raises. Every message names the variable and the values involved."""

from __future__ import annotations


class RedaxError(Exception):
    """Base class of every error raised by redax."""


class OutOfDomainError(RedaxError, ValueError):
    """A point or a box lies (partly) outside the space of a variable."""


class SpaceError(RedaxError, ValueError):
    """A space was constructed with inconsistent parameters, or used beyond what it supports."""


class UnknownVariableError(RedaxError, KeyError):
    """A variable name that the manager or the interface does not know."""

    def __str__(self) -> str:  # KeyError quotes its argument; keep the message readable
        return str(self.args[0]) if self.args else ""


class SignatureMismatchError(RedaxError, ValueError):
    """Interfaces whose inputs / outputs, spaces or managers do not agree where they must."""


class CompositionError(RedaxError, ValueError):
    """A composition that the theory forbids: shared outputs or a feedback loop."""


class NotRefinableError(RedaxError, ValueError):
    """Two interfaces violate shared refinability: nb F1 & nb F2 does not imply Eo (F1 & F2)."""


class NotASinkError(RedaxError, ValueError):
    """An operator that is defined for sinks only (input hiding, set counting) got outputs."""


class PrecisionError(RedaxError, ValueError):
    """A variable's bit precision cannot be changed as requested (e.g. coarsening a fixed grid)."""


class BDDMemoryError(RedaxError, MemoryError):
    """The BDD engine exceeded the memory cap configured on the manager."""


class SynthesisError(RedaxError, ValueError):
    """A game or a predecessor was set up inconsistently (state / control pairing, spaces)."""


class ControllerError(RedaxError, ValueError):
    """A controller query that has no answer (a state outside the winning set or the domain)."""


class PersistError(RedaxError, ValueError):
    """A saved file that is truncated, corrupt, or incompatible with this version."""


class RunFolderError(RedaxError, RuntimeError):
    """An output folder that another run holds, or that cannot hold a run's files."""


class SizeError(RedaxError, ValueError):
    """A dense array (a list of samples, a table of cells) too large to allocate or index."""


class EngineError(RedaxError, ValueError):
    """A BDD engine that is unknown or not installed, or asked for what it does not offer."""


class SlowStepWarning(UserWarning):
    """A component's successors move less than one of its cells per step: the abstraction's
    rounding to whole cells lets the adversary move a cell a step, faster than the system
    (hold inputs for more frames, or take coarser cells of that state)."""
