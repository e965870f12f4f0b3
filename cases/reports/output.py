"""Writing result files: every file goes to a temporary name first and is renamed into place."""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

# the one atomic write, shared with the modal files: the application's outputs import it from here
from carbody.reduction.io import atomic_write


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
    columns = {f"{n}_abs_m_s2_per_m": frf.magnitude(n).tolist() for n in names}  # each |H| once
    rows = [
        {"f_hz": f"{f:.6g}", **{key: f"{values[i]:.8g}" for key, values in columns.items()}}
        for i, f in enumerate(frf.f_hz.tolist())
    ]
    return write_csv(path, rows)


def write_text(path, text: str) -> Path:
    return atomic_write(Path(path), lambda tmp: Path(tmp).write_text(text))


MARKER = ".carbody-output"
MANIFEST_FORMAT = "carbody-output-manifest"


def _sha256(path: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _files(folder: Path) -> list[str]:
    """Every file under ``folder`` (relative POSIX paths), the marker excluded."""
    return sorted(
        p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file() and p.name != MARKER
    )


def read_manifest(folder: Path) -> dict | None:
    """``{relative path: sha256}`` of the files carbody wrote into ``folder``; None where the
    folder has no readable manifest."""
    marker = Path(folder) / MARKER
    try:
        data = json.loads(marker.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
        return None
    files = data.get("files")
    return files if isinstance(files, dict) else None


class OutputFolder:
    """Results of one command written to a temporary folder and moved into place on success.

    An interrupted or failed run leaves the previous outputs as they were, never a mix of old
    and new files. ``--out DIR`` may be new, empty, or a folder an earlier carbody run wrote:
    its ``.carbody-output`` manifest lists the files that run wrote with their SHA-256. Those
    files are replaced; every other file and folder there (a user's notes, a file carbody wrote
    but the user has since edited) is kept as it is, and a run that would write a file of the
    same name as one of them is refused before it starts or, where only the run knows its file
    names, before anything is moved. Nothing carbody did not write is deleted or overwritten.

    Parameters
    ----------
    out : path
        The final output folder.
    """

    def __init__(self, out):
        self.out = Path(out)
        if self.out.exists() and not self.out.is_dir():
            raise ValueError(f"--out {self.out}: is a file, not a folder")
        self.previous: dict = {}  # the earlier run's files still as it wrote them
        self.kept: list[str] = []  # everything else in the folder: the user's
        if self.out.is_dir() and any(self.out.iterdir()):
            manifest = read_manifest(self.out)
            if manifest is None:
                older = (self.out / MARKER).is_file()
                raise ValueError(
                    f"--out {self.out}: "
                    + (
                        "written by an older carbody, without the manifest that tells its files from "
                        "yours; move it away or choose a new or empty folder"
                        if older
                        else "the folder holds files that carbody did not write (no carbody manifest); "
                        "choose a new or empty folder"
                    )
                )
            for rel in _files(self.out):
                digest = manifest.get(rel)
                if digest is not None and _sha256(self.out / rel) == digest:
                    self.previous[rel] = digest
                else:
                    self.kept.append(rel)
        self.tmp = None

    def __enter__(self) -> Path:
        import tempfile

        parent = self.out.resolve().parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
            self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.", dir=parent))
            os.chmod(self.tmp, 0o777 & ~_umask())  # mkdtemp makes 0700: the usual permissions
        except OSError as exc:
            raise ValueError(f"--out {self.out}: cannot write there ({exc.strerror})") from None
        return self.tmp

    def __exit__(self, kind, exc, tb):
        import shutil

        if kind is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            return False
        written = _files(self.tmp)
        clash = sorted(set(written) & set(self.kept))
        if clash:
            shutil.rmtree(self.tmp, ignore_errors=True)
            raise ValueError(
                f"--out {self.out}: {', '.join(clash)} were not written by carbody (or were edited since) and "
                "this run writes files of those names; move them away or choose another folder "
                "(nothing was changed)"
            )
        manifest = {rel: _sha256(self.tmp / rel) for rel in written}
        text = json.dumps(
            {
                "format": MANIFEST_FORMAT,
                "note": "written by carbody: the next run into this folder replaces these files "
                "and keeps every other file",
                "files": manifest,
            },
            indent=1,
        )
        (self.tmp / MARKER).write_text(text + "\n", encoding="utf-8")
        with _no_interrupt():
            self._commit()
        return False

    def _commit(self) -> None:
        """The user's files move into the new folder, which then takes the old one's place."""
        import shutil

        for rel in self.kept:
            dest = self.tmp / rel
            dest.parent.mkdir(parents=True, exist_ok=True)
            (self.out / rel).rename(dest)
        if self.out.is_dir():
            for folder in self.out.rglob("*"):  # the user's empty folders too
                if folder.is_dir():
                    (self.tmp / folder.relative_to(self.out)).mkdir(parents=True, exist_ok=True)
        old = None
        if self.out.exists():
            old = self.tmp.with_name(self.tmp.name + ".old")
            self.out.rename(old)
        self.tmp.rename(self.out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)


class _no_interrupt:
    """Ctrl-C waits until the folder swap is done (raised right after it)."""

    def __enter__(self):
        import signal
        import threading

        self.handler = None
        self.hit = False
        if threading.current_thread() is threading.main_thread():
            self.handler = signal.signal(signal.SIGINT, lambda *_: setattr(self, "hit", True))
        return self

    def __exit__(self, *exc):
        import signal

        if self.handler is not None:
            signal.signal(signal.SIGINT, self.handler)
        if self.hit:
            raise KeyboardInterrupt
        return False


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_PENDING: dict = {}  # the figures a forked worker draws (closures cannot be sent to a process)


def _draw_one(task) -> str:
    folder, name = task
    atomic_write(Path(folder) / name, _PENDING[name])
    return name


def write_figures(folder, draws: dict) -> list[str]:
    """Write ``{file name: draw(path)}`` into ``folder``, each atomically, on two processes where
    the machine has the cores (rendering PNGs is most of a report's writing time).

    The figures are drawn by forked workers that share the caller's data (Linux); elsewhere,
    on one core or with ``CARBODY_PARALLEL=0``, one after the other here. Returns the names
    written.
    """
    from carbody.conventions import worker_processes

    names = list(draws)
    if worker_processes() < 2 or len(names) < 4:
        for name in names:
            atomic_write(Path(folder) / name, draws[name])
        return names
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    _PENDING.clear()
    _PENDING.update(draws)
    try:
        with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork")) as ex:
            return list(ex.map(_draw_one, [(str(folder), n) for n in names]))
    finally:
        _PENDING.clear()
