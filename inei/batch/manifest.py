"""The manifest: one row per rendered item, as Parquet (pyarrow) or JSON Lines, and what a re-run may skip.

A row holds the item's index, name and key (:meth:`inei.batch.plan.Item.key`), the scene,
every changed key as a column of its own (named by the key, ``materials.red.shininess``),
the frame and its time, the render's size, samples and seconds, the camera's intrinsics and
pose, each light's type, direction or position, colour and intensity, and for every output
file ``<output>_path`` (relative to the output folder) and ``<output>_sha256``.

The manifest is rewritten whole, atomically (:func:`inei.io.files.atomic_write`), every
:data:`FLUSH_SECONDS` and at the end, so it never lists a file that is not complete.
"""
from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path
from typing import Iterable

from ..io.files import atomic_write

MANIFEST_NAMES = {"parquet": "manifest.parquet", "jsonl": "manifest.jsonl"}
FLUSH_SECONDS = 2.0
CHECKSUM_CHUNK_BYTES = 1 << 20
FIRST_COLUMNS = ("index", "item", "key", "scene", "frame", "time")


def file_sha256(path) -> str:
    """SHA-256 of a file's bytes, in hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for chunk in iter(lambda: handle.read(CHECKSUM_CHUNK_BYTES), b""):
            digest.update(chunk)
    return digest.hexdigest()


def manifest_path(folder, kind: str = "parquet") -> Path:
    return Path(folder) / MANIFEST_NAMES[kind]


def output_names(row: dict) -> list[str]:
    """The outputs a row lists (``png``, ``exr``, ``normal`` …), by their ``<name>_path`` columns."""
    return [column[:-len("_path")] for column in row if column.endswith("_path") and row[column] is not None]


def _columns(rows: list[dict]) -> list[str]:
    names = list(FIRST_COLUMNS)
    for row in rows:
        names += [name for name in row if name not in names]
    return names


def _pyarrow():
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:  # pragma: no cover - a dependency of the package
        raise RuntimeError("a Parquet manifest needs pyarrow: pip install pyarrow (or use manifest = \"jsonl\")") from None
    return pyarrow


def to_table(rows: list[dict]):
    """The rows as a ``pyarrow.Table``; a column whose values have no one type (1.0 and [1, 1, 1]) holds JSON text."""
    pa = _pyarrow()
    names = _columns(rows)
    arrays = []
    for name in names:
        values = [row.get(name) for row in rows]
        try:
            arrays.append(pa.array(values))
        except (pa.ArrowInvalid, pa.ArrowTypeError):
            arrays.append(pa.array([None if v is None else json.dumps(v) for v in values], pa.string()))
    return pa.table(arrays, names=names) if names else pa.table({})


def write_manifest(rows: Iterable[dict], folder, kind: str = "parquet") -> Path:
    """Write the rows, sorted by index, atomically; returns the manifest's path."""
    rows = sorted(rows, key=lambda row: row["index"])
    path = manifest_path(folder, kind)
    with atomic_write(path) as temp:
        if kind == "parquet":
            _pyarrow().parquet.write_table(to_table(rows), temp)
        else:
            with open(temp, "w", encoding="utf-8") as handle:
                for row in rows:
                    handle.write(json.dumps(row, sort_keys=False) + "\n")
    return path


def read_manifest(folder, kind: str = "parquet") -> list[dict]:
    """The rows of an existing manifest ([] if there is none, or it cannot be read: its items are rendered again)."""
    path = manifest_path(folder, kind)
    if not path.is_file():
        return []
    try:
        if kind == "parquet":
            return _pyarrow().parquet.read_table(path).to_pylist()
        with open(path, encoding="utf-8") as handle:
            return [json.loads(line) for line in handle if line.strip()]
    except Exception as error:  # a manifest is only ever replaced whole; this is a foreign or damaged file
        warnings.warn(f"{path}: cannot read the manifest ({error}); every item is rendered again", stacklevel=2)
        return []


def is_finished(row: dict, key: str, folder) -> bool:
    """Whether ``row`` is the item with ``key`` and each of its files is there with the checksum it had."""
    if row.get("key") != key:
        return False
    names = output_names(row)
    if not names:
        return False
    for name in names:
        path = Path(folder) / row[f"{name}_path"]
        if not path.is_file() or file_sha256(path) != row.get(f"{name}_sha256"):
            return False
    return True
