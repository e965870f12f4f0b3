"""``carbody check FILE``: validate a vehicle or study file and list its resolved values.

Every value is shown with its unit (from the key name) and its provenance tag as written on its
line of the file ([S] stated, [T] typical, [F] fitted, [D] derived, [A] assumed); a value the
file does not give is marked ``default``.
"""

from __future__ import annotations

import re
from pathlib import Path

from .errors import unit_of

_HEADER = re.compile(r"^\s*(\[\[?)\s*([\w.\-]+)\s*\]\]?")
_KEY = re.compile(r"^\s*([\w\-]+)\s*=")
_TAG = re.compile(r"#\s*(\[[STFDA]\])")


def provenance_tags(text: str) -> dict:
    """``{dotted.path: tag}`` of every ``key = value  # [X] ...`` line of a TOML text."""
    tags, table, counts = {}, "", {}
    for line in text.splitlines():
        h = _HEADER.match(line)
        if h:
            name = h.group(2)
            if h.group(1) == "[[":
                counts[name] = counts.get(name, -1) + 1
                table = f"{name}[{counts[name]}]"
            else:
                # a sub-table of the latest array element: equipment.mount → equipment[i].mount
                head = name.split(".")[0]
                table = name.replace(head, f"{head}[{counts[head]}]", 1) if head in counts else name
            continue
        k, t = _KEY.match(line), _TAG.search(line)
        if k and t:
            tags[f"{table}.{k.group(1)}" if table else k.group(1)] = t.group(1)
    return tags


def _flatten(data, prefix=""):
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _flatten(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(data, list) and data and all(isinstance(v, dict) for v in data):
        for i, v in enumerate(data):
            yield from _flatten(v, f"{prefix}[{i}]")
    else:
        yield prefix, data


def check(path) -> tuple[str, list[str]]:
    """(kind, lines) of a valid file: 'vehicle', 'study' or 'calibration', and one line per resolved value.

    Raises
    ------
    InputError
        Every problem of the file.
    """
    from .study import load_study
    from .vehicle_file import read_toml, read_vehicle_file, resolve_input

    p = Path(path)
    if not p.is_file():
        # a shipped name: a vehicle case, a study or a calibration
        for folder in ("vehicles", "studies", "calibrations"):
            try:
                p = resolve_input(path, folder)
                break
            except FileNotFoundError:
                if folder == "calibrations":
                    raise
    raw = read_toml(p)
    if "calibration" in raw:
        from .calibration import Calibration

        kind = "calibration"
        cal = Calibration(p)
        values = cal.spec.model_dump(exclude_none=True)
        extra = [
            f"{len(cal.spec.parameter)} parameters, {len(cal.spec.target)} targets; vehicle {cal.vehicle_path}"
        ]
    elif "study" in raw:
        kind = "study"
        study = load_study(p)
        from .schema import StudyFile

        values = StudyFile.model_validate(raw).model_dump(exclude_none=True)
        extra = [f"{len(study.cases())} cases; vehicle {study.vehicle}"]
    else:
        kind = "vehicle"
        _, spec = read_vehicle_file(p)
        values = spec.model_dump(exclude_none=True)
        extra = []
    tags = provenance_tags(p.read_text(encoding="utf-8-sig"))
    given = {k for k, _ in _flatten(raw)}
    lines = []
    for key, value in _flatten(values):
        unit = unit_of(key.rsplit(".", 1)[-1])
        tag = tags.get(key, "" if key in given else "default")
        shown = f"{value!r}" + (f" {unit}" if unit and unit != "-" else "")
        lines.append(f"{key:<48} {shown:<28} {tag}")
    return kind, lines + extra
