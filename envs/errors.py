"""Error type for bad input to the environments and simulators.

``envs`` cannot import ``redax.errors`` (the package imports gymnasium, pymunk and numpy
only), so it defines its own. It subclasses :class:`ValueError` so callers that catch
``ValueError`` keep working.
"""

from __future__ import annotations


class EnvInputError(ValueError):
    """Bad input to an environment or simulator; the message names the variable and value."""
