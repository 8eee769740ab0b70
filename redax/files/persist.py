"""Save and load interfaces, and the bundle every redax file is: one versioned, checksummed,
compact file.

A file holds the BDD roots (a compressed node table, `redax.files.bundle_format`), the spaces, names
and precisions of the variables, the variable order, the library version, free-form metadata
(how the abstraction was made: sampler, over-approximator, sound or empirical) and a SHA-256
checksum of all of that. Files of format version 1 (one JSON document with dd's JSON dump
inside, 10-20x larger and slower to load) still load, and `write_bundle(..., version=1)`
writes them for earlier releases.
Writing is atomic: the file is written beside its target (`.tmp-<pid>-*`, removed by
`remove_stale_temporaries` once that process is gone) and moved over it in one `os.replace`.
Loading works in a fresh process and a fresh manager, and names what is wrong with a bad file.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import BinaryIO

from redax.core.bdd import Manager, Node, split_bit
from redax.core.interface import Interface
from redax.core.spaces import DiscreteSet, DynamicCover, EmbeddedGrid, FixedCover, Space
from redax.core.types import JSON, JSONObject
from redax.errors import PersistError, SpaceError
from redax.files.bundle_format import MAGIC, VERSION, canonical, decode, encode, node_table
from redax.files.json_fields import json_ints, json_object, json_str, json_strings

FORMAT = "redax"


# ------------------------------------------------------------------------------------ spaces
def space_to_dict(space: Space) -> JSONObject:
    """A JSON-able description of a space."""
    if isinstance(space, DynamicCover):
        return {"type": "DynamicCover", "lb": space.lb, "ub": space.ub, "periodic": space.periodic}
    if isinstance(space, FixedCover):
        return {"type": "FixedCover", "lb": space.lb, "ub": space.ub, "bins": space.bins,
                "periodic": space.periodic}
    if isinstance(space, EmbeddedGrid):
        return {"type": "EmbeddedGrid", "num": space.num, "lb": space.lb, "ub": space.ub}
    if isinstance(space, DiscreteSet):
        out: JSONObject = {"type": "DiscreteSet", "n": space.n}
        if space.values is not None:
            out["values"] = list(space.values)
        return out
    raise PersistError(f"cannot save a space of type {type(space).__name__}")


def space_from_dict(d: Mapping[str, JSON]) -> Space:
    """Inverse of `space_to_dict`. A `DiscreteSet` saved without `values` (by earlier
    releases, or a plain one) loads without them: its controller inputs are indices."""
    kinds: dict[str, Callable[..., Space]] = {
        "DynamicCover": DynamicCover, "FixedCover": FixedCover,
        "EmbeddedGrid": EmbeddedGrid, "DiscreteSet": DiscreteSet}
    try:
        cls = kinds[json_str(d["type"], "a space's type")]
        args = {k: v for k, v in d.items() if k != "type"}
        return cls(**args)
    except (KeyError, TypeError, SpaceError) as exc:
        raise PersistError(f"unknown or malformed space description {dict(d)!r}") from exc


# ------------------------------------------------------------------------------------ bundles
@dataclass
class Bundle:
    """What a file holds: named BDD roots over named variables, plus metadata."""

    kind: str
    roots: dict[str, Node]
    variables: dict[str, Space]
    payload: JSONObject = field(default_factory=dict)


TEMP_PREFIX = ".tmp-"
"""Temporary files are named `.tmp-<pid>-<random><suffix>`, beside the file they become."""


def atomic_write(path: str | os.PathLike, write: Callable[[BinaryIO], None], suffix: str = ""
                 ) -> None:
    """Write a file atomically: `write(fh)` into a temporary file beside `path` (named by this
    process's id), fsync, then one `os.replace`; the temporary is removed on any failure."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    import tempfile  # imported on use, like hashlib: `import redax` stays light

    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f"{TEMP_PREFIX}{os.getpid()}-", suffix=suffix)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600 files; save like open() would
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def remove_stale_temporaries(folder: str | os.PathLike) -> list[str]:
    """Delete the temporary files in `folder` whose writing process is gone (killed before it
    could clean up); returns their paths."""
    folder = os.fspath(folder)
    gone: list[str] = []
    try:
        names = os.listdir(folder)
    except OSError:
        return gone
    for name in names:
        m = re.fullmatch(re.escape(TEMP_PREFIX) + r"(\d+)-.*", name)
        if m and not process_alive(int(m.group(1))):
            path = os.path.join(folder, name)
            with contextlib.suppress(OSError):
                os.unlink(path)
                gone.append(path)
    return gone


def process_alive(pid: int) -> bool:
    """Whether a process with id `pid` runs on this machine."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def write_bundle(path: str | os.PathLike, mgr: Manager, bundle: Bundle, version: int = VERSION
                 ) -> None:
    """Write a bundle atomically to `path` (nothing but that file is written): the binary
    format (version 2, `redax.files.bundle_format`), or with `version=1` the JSON of earlier
    releases (which they can read)."""
    from redax.version import __version__

    if not bundle.roots:
        raise PersistError("nothing to save: a bundle needs at least one BDD root")
    if version not in (1, VERSION):
        raise PersistError(f"cannot write format version {version!r}: 1 or {VERSION}")
    # a reduced BDD's nodes are labelled by its support only, so the table's bits are the
    # union of the roots' supports (one traversal, not one per root)
    table = mgr.node_table(bundle.roots) if version == VERSION else None
    used = table.bits if table is not None else {b for r in bundle.roots.values()
                                                 for b in mgr.support(r)}
    support = sorted(used, key=mgr.level_of)
    body: JSONObject = {
        "format": FORMAT,
        "library_version": __version__,
        "kind": bundle.kind,
        "variables": {n: space_to_dict(s) for n, s in bundle.variables.items()},
        "order": [*support],
        "payload": bundle.payload,
    }
    data = _json_file(mgr, bundle, body) if table is None else encode(body, table)
    def write(fh: BinaryIO) -> None:
        fh.write(data)

    atomic_write(path, write, suffix=".redax")


def _json_file(mgr: Manager, bundle: Bundle, body: JSONObject) -> bytes:
    """The bytes of a version 1 file: one JSON document, dd's JSON dump inside."""
    # dd cannot load a JSON dump with a constant root: constants are saved by value
    constants: JSONObject = {k: r == mgr.true for k, r in bundle.roots.items()
                 if r == mgr.true or r == mgr.false}
    roots = {k: r for k, r in bundle.roots.items() if k not in constants}
    body = {**body, "format_version": 1, "bdd": mgr.dumps(roots) if roots else ""}
    if constants:
        body["constants"] = constants
    import hashlib

    canon = canonical(body)  # serialized once: the checksum's text is the file's
    checksum = hashlib.sha256(canon).hexdigest()
    return canon[:-1] + f',"checksum":"{checksum}"}}'.encode()


def read_document(path: str | os.PathLike, kind: str | None = None) -> JSONObject:
    """The checked header of a redax file: format, version, checksum and `kind` (a version 1
    file's whole JSON document)."""
    return _read(path, kind)[0]


def _read(path: str | os.PathLike, kind: str | None) -> tuple[JSONObject, bytes | None]:
    """The checked header and, in a binary file, the compressed nodes (None in version 1)."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except OSError as exc:
        raise PersistError(f"cannot read {path!r}: {exc.strerror}") from exc
    if raw.startswith(MAGIC):
        doc, blob = decode(raw, path)
    else:
        doc, blob = _json_document(raw, path), None
    if doc.get("format") != FORMAT:
        raise PersistError(f"{path!r} is not a redax file (no 'format': 'redax' header)")
    if doc.get("format_version") != (1 if blob is None else VERSION):
        raise PersistError(
            f"{path!r} has format version {doc.get('format_version')!r}; this redax reads "
            f"version 1 (JSON) and version {VERSION} (binary)"
        )
    if kind is not None and doc.get("kind") != kind:
        raise PersistError(f"{path!r} holds a {doc.get('kind')!r}, not a {kind!r}")
    return doc, blob


def _json_document(raw: bytes, path: str) -> JSONObject:
    """The checked JSON document of a version 1 file."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PersistError(f"{path!r} is not a redax file: it holds binary data (byte "
                           f"{exc.start} is not text) but not the redax header") from exc
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PersistError(
            f"{path!r} is not a complete redax file (truncated or corrupt JSON at character "
            f"{exc.pos} of {len(text)})"
        ) from exc
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise PersistError(f"{path!r} is not a redax file (no 'format': 'redax' header)")
    import hashlib

    checksum = doc.pop("checksum", None)
    if doc.get("format_version") == 1 and checksum != hashlib.sha256(canonical(doc)).hexdigest():
        raise PersistError(f"{path!r} is corrupt: its checksum does not match its contents")
    return doc


def read_bundle(path: str | os.PathLike, mgr: Manager | None = None, kind: str | None = None
                ) -> tuple[Manager, Bundle]:
    """Read a bundle (into `mgr`, or a fresh manager), checking format, version and checksum."""
    path = os.fspath(path)
    doc, blob = _read(path, kind)
    mgr = Manager() if mgr is None else mgr
    variables = {n: _with_known_values(mgr, n, space_from_dict(json_object(d, f"space {n!r}")))
                 for n, d in json_object(doc["variables"], "variables").items()}
    for n, s in variables.items():
        mgr.register(n, s)
    _declare_in_order(mgr, json_strings(doc["order"], "the bit order"))
    try:
        roots = _json_roots(mgr, doc) if blob is None else mgr.from_node_table(
            node_table(doc, blob))
    except Exception as exc:  # noqa: BLE001 - dd and zlib raise several types on bad input
        raise PersistError(f"{path!r}: the embedded BDD could not be loaded ({exc})") from exc
    return mgr, Bundle(json_str(doc["kind"], "kind"), roots, variables,
                       json_object(doc.get("payload", {}), "payload"))


def _with_known_values(mgr: Manager, name: str, space: Space) -> Space:
    """A `DiscreteSet` saved without values (by an earlier release) takes the values of the
    same-sized `DiscreteSet` that `mgr` binds `name` to: the control it was built for (e.g. a
    game checkpoint resumed into its problem's manager)."""
    known = mgr.variables.get(name)
    if (isinstance(space, DiscreteSet) and space.values is None
            and isinstance(known, DiscreteSet) and known.n == space.n):
        return known
    return space


def _json_roots(mgr: Manager, doc: Mapping[str, JSON]) -> dict[str, Node]:
    """The roots of a version 1 document: constants by value, the others in dd's JSON dump."""
    roots = {k: mgr.true if v else mgr.false
             for k, v in json_object(doc.get("constants", {}), "constants").items()}
    if doc["bdd"]:
        roots.update(mgr.loads(str(doc["bdd"])))
    return roots


def _declare_in_order(mgr: Manager, order: list[str]) -> None:
    """Declare the saved bits, in the saved order, before loading the BDD."""
    for b in order:
        var, k = split_bit(b)
        mgr.ensure_bits(var, k + 1)


# ------------------------------------------------------------------------------------ interfaces
def save_interface(path: str | os.PathLike, f: Interface, **extra: object) -> None:
    """Save one interface (with its `meta` and any `extra` metadata)."""
    payload: JSONObject = {
        "inputs": [*f.inputs],
        "outputs": [*f.outputs],
        "prec": {**f.prec},
        "meta": jsonable(f.meta),
        "extra": jsonable(extra),
    }
    write_bundle(path, f.mgr, Bundle("interface", {"pred": f.pred}, f.vars, payload))


def load_interface(path: str | os.PathLike, mgr: Manager | None = None) -> Interface:
    """Load an interface saved by `save_interface`."""
    mgr, b = read_bundle(path, mgr, kind="interface")
    p = b.payload
    try:
        ins = {n: b.variables[n] for n in json_strings(p["inputs"], "inputs")}
        outs = {n: b.variables[n] for n in json_strings(p["outputs"], "outputs")}
        meta = p.get("meta")
        return Interface(mgr, ins, outs, b.roots["pred"], bits=json_ints(p["prec"], "prec"),
                         meta=None if meta is None else json_object(meta, "meta"))
    except KeyError as exc:
        raise PersistError(f"{os.fspath(path)!r} lacks the interface field {exc}") from exc


def jsonable(obj: object) -> JSON:
    """Metadata as plain JSON values (numbers, strings, lists, dicts); others as their repr."""
    try:
        plain: JSON = json.loads(json.dumps(obj))
        return plain
    except TypeError:
        if isinstance(obj, Mapping):
            return {str(k): jsonable(v) for k, v in obj.items()}
        if isinstance(obj, list | tuple):
            return [jsonable(v) for v in obj]
        return repr(obj)
