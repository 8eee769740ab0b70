"""Files: the versioned, checksummed bundle every redax file is, interfaces in it, and the
checkpoints of long computations. It knows formats and the core, nothing of controllers."""

from redax.files.checkpoint import Checkpoint
from redax.files.persist import load_interface, save_interface

__all__ = [
    "Checkpoint", "load_interface", "save_interface",
]
