"""Export a saved controller for use outside Python: a numpy lookup table, C source, or both.

    redax export controller.redax --npz table.npz          # grid + allowed-input bitmasks
    redax export controller.redax --c out/ --name dubins   # out/dubins.h and out/dubins.c

The `.npz` loads with numpy alone; the C is C99 with `NAME_allowed(x)` and `NAME_pick(x)`.
docs/export.md describes both. The grid must have at most --max-cells cells. A cascade file
exports each level on its own: `NAME_outer` and `NAME_inner_<source>_<target>` (and
`FILE_outer.npz`, ...); the lander's outer grid has 2^27 cells, more than the default
--max-cells, so it needs --max-cells 134217728 (a table of 2^27 cells).
"""

from __future__ import annotations

import argparse

from redax.core.dense import MAX_CELLS
from redax.export.export_c import export_c
from redax.export.lookup_table import export_npz
from redax.files.persist import read_document
from redax.pipeline.cascade_file import KIND as CASCADE
from redax.pipeline.cascade_file import load_cascade
from redax.synthesis.controller_files import load_controller
from redax_cli.flags import whole


def parse(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("controller", help="a controller file (controller.redax)")
    p.add_argument("--npz", default=None, help="write the lookup table to this .npz file")
    p.add_argument("--c", dest="c_folder", default=None,
                   help="write NAME.h and NAME.c into this folder")
    p.add_argument("--name", default="redax_controller",
                   help="the C file names and identifier prefix (default: redax_controller)")
    p.add_argument("--max-cells", type=whole(1), default=MAX_CELLS,
                   help=f"largest state grid exported (default: {MAX_CELLS})")
    args = p.parse_args(argv)
    if args.npz is None and args.c_folder is None:
        p.error("nothing to export: give --npz FILE, --c FOLDER or both")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    if read_document(args.controller).get("kind") == CASCADE:
        saved = load_cascade(args.controller)
        levels = {"outer": saved.outer, **{f"inner_{_ident(s)}_{_ident(t)}": c
                                           for (s, t), c in saved.inner.items()}}
    else:
        levels = {"": load_controller(args.controller)}
    for part, controller in levels.items():
        name = f"{args.name}_{part}" if part else args.name
        if args.npz is not None:
            path = args.npz if not part else args.npz.replace(".npz", "") + f"_{part}.npz"
            table = export_npz(controller, path, args.max_cells)
            print(f"wrote {path}: {len(table.mask):,} cells x {len(table.inputs)} inputs")
        if args.c_folder is not None:
            for path in export_c(controller, args.c_folder, name, args.max_cells):
                print(f"wrote {path}")
    return 0


def _ident(reference: str) -> str:
    """A reference name as part of a C identifier: `-a` -> `neg_a`, `+a` -> `pos_a`."""
    return reference.replace("-", "neg_").replace("+", "pos_").replace(".", "_")
