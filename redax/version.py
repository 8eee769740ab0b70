"""The library's version, written into every file it saves."""

__version__ = "0.1.0"
