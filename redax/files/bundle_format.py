"""The binary container of redax files (format version 2): a JSON header and a node table.

    MAGIC (8 bytes) | header length (8 bytes, little-endian) | header (JSON) | nodes (zlib)

The header holds everything but the BDD nodes (format, version, kind, spaces, payload, the
bit names `bits` and the roots as references into the table) and `checksum`, the SHA-256 of the
header without it, a newline, and the compressed nodes. The nodes are a `redax.core.bdd.NodeTable`:
three little-endian columns `var`, `low`, `high` of `nodes.count` rows each, in the smallest
unsigned types that hold them (`nodes.var`, `nodes.ref`), concatenated, then zlib-compressed.
Version 1 files were one JSON document with dd's JSON dump inside; `redax.files.persist` reads both.
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Mapping

import numpy as np

from redax.core.bdd import NodeTable
from redax.core.types import JSON, JSONObject
from redax.errors import PersistError
from redax.files.json_fields import json_int, json_object, json_str, json_strings

MAGIC = b"\x89redax\r\n"
"""The first 8 bytes of a binary redax file (not UTF-8, so no text tool takes it for JSON)."""

VERSION = 2


def canonical(body: Mapping[str, JSON]) -> bytes:
    """The one serialization of a header that checksums are taken over."""
    return json.dumps(body, sort_keys=True, separators=(",", ":")).encode()


def _checksum(header: bytes, blob: bytes) -> str:
    import hashlib  # imported on use: its OpenSSL start-up is a few ms of `import redax`

    return hashlib.sha256(header + b"\n" + blob).hexdigest()


def _smallest(values: list[int]) -> np.dtype:
    top = max(values, default=0)
    return next(np.dtype(t) for t in ("<u1", "<u2", "<u4", "<u8") if top <= np.iinfo(t).max)


def encode(header: Mapping[str, JSON], table: NodeTable) -> bytes:
    """The bytes of a file: `header` (JSON-able, without the table's fields) and `table`."""
    var_t, ref_t = _smallest(table.var), _smallest(table.low + table.high)
    columns = [np.asarray(table.var, dtype=var_t), np.asarray(table.low, dtype=ref_t),
               np.asarray(table.high, dtype=ref_t)]
    blob = zlib.compress(b"".join(c.tobytes() for c in columns), 1)
    body: JSONObject = {**header, "format_version": VERSION, "bits": [*table.bits],
                        "roots": {**table.roots},
            "nodes": {"count": len(table.var), "var": var_t.str, "ref": ref_t.str,
                      "compression": "zlib", "bytes": len(blob)}}
    text = canonical(body)
    full = canonical({**body, "checksum": _checksum(text, blob)})
    return MAGIC + len(full).to_bytes(8, "little") + full + blob


def decode(raw: bytes, path: str) -> tuple[JSONObject, bytes]:
    """The checked header of a binary file and its compressed nodes (`PersistError` naming
    `path` when the file is truncated or corrupt). A header of another version is returned
    unchecked, for the caller to refuse by its version."""
    size = int.from_bytes(raw[8:16], "little")
    if len(raw) < 16 + size:
        raise PersistError(f"{path!r} is not a complete redax file (truncated: its header "
                           f"needs {16 + size} bytes, the file has {len(raw)})")
    try:
        doc: JSONObject = json.loads(raw[16:16 + size].decode("utf-8"))
        checksum, blob = doc.pop("checksum"), raw[16 + size:]
        if doc.get("format_version") != VERSION:
            return doc, blob
        expected = json_int(json_object(doc["nodes"])["bytes"])
    except (UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError, PersistError) as exc:
        raise PersistError(f"{path!r} is corrupt: its header is not a redax header") from exc
    if len(blob) != expected:
        raise PersistError(f"{path!r} is not a complete redax file (truncated or corrupt: "
                           f"{len(blob)} of its {expected} bytes of BDD nodes)")
    if checksum != _checksum(canonical(doc), blob):
        raise PersistError(f"{path!r} is corrupt: its checksum does not match its contents")
    return doc, blob


def node_table(doc: Mapping[str, JSON], blob: bytes) -> NodeTable:
    """The `NodeTable` of a checked header and its compressed nodes."""
    nodes = json_object(doc["nodes"], "nodes")
    n, var_t, ref_t = (json_int(nodes["count"], "nodes.count"),
                       np.dtype(json_str(nodes["var"], "nodes.var")),
                       np.dtype(json_str(nodes["ref"], "nodes.ref")))
    data = zlib.decompress(blob)
    var = np.frombuffer(data, var_t, n)
    refs = np.frombuffer(data, ref_t, 2 * n, offset=n * var_t.itemsize)
    return NodeTable(json_strings(doc["bits"], "bits"), var.tolist(), refs[:n].tolist(),
                     refs[n:].tolist(),
                     {k: json_int(r, "a root")
                      for k, r in json_object(doc["roots"], "roots").items()})
