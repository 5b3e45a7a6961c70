"""Class labels of the shapes of a collection: from a CSV file, or from the file names.

Default rule (:func:`label_from_name`): the file stem up to its last ``_``; a stem without
``_`` loses its trailing digit run and the separators before it
(``cat_3.off`` → ``cat``, ``tr_reg_012.off`` → ``tr_reg``, ``wolf0.off`` → ``wolf``,
``camel-gallop-01.off`` → ``camel-gallop``, ``horse.off`` → ``horse``).

A labels CSV has a header with the columns ``file`` and ``label`` (any others, e.g.
``category``, are kept as extra fields); ``file`` is matched against a shape's path
relative to the collection, its file name or its stem.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

from .._deprecation import deprecated_signature
from ..errors import InputError


def label_from_name(path) -> str:
    """The default class label of a mesh file (the rule of the module docstring).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    str
    """
    stem = Path(path).stem
    if "_" in stem:
        head = stem.rsplit("_", 1)[0]
        return head or stem
    m = re.fullmatch(r"(.*?)[-_. ]*\d+", stem)
    return m.group(1) if m and m.group(1) else stem


def read_table(csv_path) -> dict[str, dict[str, str]]:
    """``{file: row}`` from a labels CSV (rows are dicts of every column)."""
    csv_path = Path(csv_path)
    with open(csv_path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows or not {"file", "label"} <= set(rows[0]):
        raise InputError(f"{csv_path}: a labels CSV needs a header with 'file' and 'label' "
                         "columns")
    table = {}
    for i, r in enumerate(rows, start=2):
        if not r["file"] or not r["label"]:
            raise InputError(f"{csv_path}, line {i}: empty file or label")
        if r["file"] in table:
            raise InputError(f"{csv_path}, line {i}: {r['file']!r} is listed twice")
        table[r["file"]] = {k: (v or "") for k, v in r.items() if k is not None}
    return table


def lookup(table: dict, relpath: str) -> dict | None:
    """The row of ``table`` for a shape: by relative path, file name or stem."""
    p = Path(relpath)
    for key in (p.as_posix(), p.name, p.stem):
        if key in table:
            return table[key]
    return None


@deprecated_signature(keyword_only=("field",))
def labels_for(relpaths, csv_path=None, *, field: str = "label") -> list[str]:
    """The labels (or another CSV column) of the given shapes.

    Parameters
    ----------
    relpaths : sequence of str
        The shapes' paths relative to the collection.
    csv_path : str or Path, optional
        A labels CSV (module docstring); without it, :func:`label_from_name`.
    field : str
        The column to read.

    Returns
    -------
    list of str

    Raises
    ------
    InputError
        On a malformed CSV, a shape missing from it, a missing column, or a ``field`` other
        than ``"label"`` without a CSV.
    """
    if csv_path is None:
        if field != "label":
            raise InputError(f"field {field!r} needs a labels CSV")
        return [label_from_name(p) for p in relpaths]
    table = read_table(csv_path)
    out = []
    for p in relpaths:
        row = lookup(table, p)
        if row is None:
            raise InputError(f"{csv_path}: no row for {p!r}")
        if field not in row:
            raise InputError(f"{csv_path}: no column {field!r}")
        out.append(row[field])
    return out


__all__ = ["label_from_name", "read_table", "lookup", "labels_for"]
