"""Writing result files: every file goes to a temporary name first and is renamed into place."""

from __future__ import annotations

import csv
import json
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


def write_json(path, data) -> Path:
    """``data`` as indented JSON."""
    text = json.dumps(data, indent=2) + "\n"
    return atomic_write(Path(path), lambda tmp: Path(tmp).write_text(text))


def write_text(path, text: str) -> Path:
    return atomic_write(Path(path), lambda tmp: Path(tmp).write_text(text))
