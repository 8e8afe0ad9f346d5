"""Taught paths as CSV: a header ``t,x,y,yaw`` then one pose a line.

Columns: ``t`` seconds (any epoch, never decreasing), ``x``, ``y`` metres and ``yaw`` radians
in the ``map`` frame. The header names the columns, so their order may differ; extra columns
are refused (a typo would otherwise go unnoticed). Blank lines are skipped.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from virtual_borders.atomic import write_text_atomic
from virtual_borders.errors import BorderError

if TYPE_CHECKING:
    import _csv

__all__ = ["PATH_COLUMNS", "PathFileError", "load_path_csv", "save_path_csv"]

PATH_COLUMNS = ("t", "x", "y", "yaw")


class PathFileError(BorderError):
    """A taught-path CSV file is missing, malformed or holds bad values; names the file."""

    def __init__(self, path: Path | str, reason: str) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


def _header_order(path: Path, header: list[str] | None) -> list[int]:
    if header is None:
        raise PathFileError(path, "empty file: expected a header 't,x,y,yaw'")
    names = [h.strip().lower() for h in header]
    if sorted(names) != sorted(PATH_COLUMNS):
        raise PathFileError(
            path,
            f"header must name the columns t,x,y,yaw, got {','.join(h.strip() for h in header)}",
        )
    return [names.index(c) for c in PATH_COLUMNS]


def _parse_rows(path: Path, reader: _csv.Reader, order: list[int]) -> list[list[float]]:
    rows: list[list[float]] = []
    for record in reader:
        if not record or all(not f.strip() for f in record):
            continue
        line = reader.line_num
        if len(record) != len(PATH_COLUMNS):
            raise PathFileError(path, f"line {line}: expected 4 values, got {len(record)}")
        try:
            values = [float(record[i]) for i in order]
        except ValueError:
            raise PathFileError(path, f"line {line}: not a number in {','.join(record)}") from None
        if not all(math.isfinite(v) for v in values):
            raise PathFileError(path, f"line {line}: NaN or infinite value")
        if rows and values[0] < rows[-1][0]:
            raise PathFileError(path, f"line {line}: time goes backwards ({values[0]} s)")
        rows.append(values)
    return rows


def load_path_csv(path: Path | str) -> npt.NDArray[np.float64]:
    """The poses (N, 4) ``t, x, y, yaw`` of a path CSV; :class:`PathFileError` for a missing
    file, a bad header, a malformed line (named by number), non-finite values, time going
    backwards or no pose at all. A UTF-8 byte-order mark (as spreadsheet programs write)
    is skipped."""
    file = Path(path)
    try:
        text = file.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise PathFileError(file, "no such path file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise PathFileError(file, f"cannot read: {exc}") from None
    reader = csv.reader(io.StringIO(text))
    try:
        order = _header_order(file, next(reader, None))
        rows = _parse_rows(file, reader, order)
    except csv.Error as exc:
        raise PathFileError(file, f"line {reader.line_num}: {exc}") from None
    if not rows:
        raise PathFileError(file, "no poses after the header")
    return np.array(rows, dtype=np.float64)


def save_path_csv(path: Path | str, poses: npt.ArrayLike) -> None:
    """Write poses (N, 4) ``t, x, y, yaw`` as a path CSV, atomically (``repr`` precision)."""
    arr = np.asarray(poses, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != len(PATH_COLUMNS):
        raise BorderError(f"poses must have shape (N, 4) t,x,y,yaw, got {arr.shape}")
    lines = [",".join(PATH_COLUMNS)]
    lines.extend(",".join(repr(float(v)) for v in row) for row in arr)
    write_text_atomic(path, "\n".join(lines) + "\n")
