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


def write_frf_csv(path, frf, names=None) -> Path:
    """f [Hz] and |H| [(m/s²)/m] of the FRF outputs ``names`` (default all) as CSV."""
    names = tuple(names or frf.names)
    rows = [
        {"f_hz": f"{f:.6g}", **{f"{n}_abs_m_s2_per_m": f"{frf.magnitude(n)[i]:.8g}" for n in names}}
        for i, f in enumerate(frf.f_hz)
    ]
    return write_csv(path, rows)


def write_text(path, text: str) -> Path:
    return atomic_write(Path(path), lambda tmp: Path(tmp).write_text(text))


MARKER = ".carbody-output"


class OutputFolder:
    """Results of one command written to a temporary folder and renamed into place on success.

    An interrupted or failed run leaves the previous outputs as they were, never a mix of old
    and new files. Policy: ``--out DIR`` must be new, empty, or a folder an earlier carbody run
    wrote (it holds a ``.carbody-output`` marker); such a folder is replaced as a whole. Any
    other folder is refused, so that no file of the user's is deleted.

    Parameters
    ----------
    out : path
        The final output folder.
    """

    def __init__(self, out):
        self.out = Path(out)
        if self.out.exists() and not self.out.is_dir():
            raise ValueError(f"--out {self.out}: is a file, not a folder")
        if self.out.is_dir() and any(self.out.iterdir()) and not (self.out / MARKER).is_file():
            raise ValueError(
                f"--out {self.out}: the folder holds files that carbody did not write; "
                "choose a new or empty folder (a folder of an earlier carbody run is replaced)"
            )
        self.tmp = None

    def __enter__(self) -> Path:
        import tempfile

        parent = self.out.resolve().parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.", dir=parent))
        except OSError as exc:
            raise ValueError(f"--out {self.out}: cannot write there ({exc.strerror})") from None
        return self.tmp

    def __exit__(self, kind, exc, tb):
        import shutil

        if kind is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        (self.tmp / MARKER).write_text("written by carbody; the folder is replaced by the next run\n")
        old = None
        if self.out.exists():
            old = self.tmp.with_name(self.tmp.name + ".old")
            self.out.rename(old)
        self.tmp.rename(self.out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return False
