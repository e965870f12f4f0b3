"""Writing result files: every file goes to a temporary name first and is renamed into place."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

from reduction.io import atomic_write


def write_csv(path, rows: list[dict], fieldnames=None) -> Path:
    """Rows of dicts as CSV (columns: ``fieldnames`` or the first row's keys)."""
    if not rows:
        raise ValueError(f"no rows to write to {path}")
    fields = list(fieldnames or rows[0])

    def write(tmp):
        with open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=fields)
            w.writeheader()
            w.writerows(rows)

    return atomic_write(Path(path), write)


def _finite(obj):
    """NaN and infinities become null: strict JSON has no such numbers."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def write_json(path, data) -> Path:
    """``data`` as indented, strict JSON (non-finite numbers written as null)."""
    text = json.dumps(_finite(data), indent=2, allow_nan=False) + "\n"
    return atomic_write(Path(path), lambda tmp: Path(tmp).write_text(text))


def write_text(path, text: str) -> Path:
    return atomic_write(Path(path), lambda tmp: Path(tmp).write_text(text))
