"""Export: a controller leaves redax as a lookup table, C source, or a figure."""

from redax.export.export_c import export_c
from redax.export.lookup_table import LookupTable, export_npz, lookup_table

__all__ = [
    "export_c", "export_npz", "lookup_table", "LookupTable",
]
