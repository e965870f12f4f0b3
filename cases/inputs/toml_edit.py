"""Vehicle files written back with some values changed and every comment kept (tomlkit).

The shipped vehicle files carry the provenance of each number as a comment beside it ([S], [T],
[F], [D], [A]); a designed or calibrated vehicle is the original text with only the changed
values replaced, each with its own new tag, so every other value keeps its source.
"""

from __future__ import annotations

import tomllib
from pathlib import Path


def check_target(path, source, force: bool, option: str = "--write-vehicle") -> Path:
    """Refuse to write over the input vehicle file, or over any existing file unless ``force``."""
    path = Path(path)
    if path.exists() and path.resolve() == Path(source).resolve():
        raise ValueError(
            f"{option} {path}: that is the input vehicle file; write the new vehicle to another file"
        )
    if path.is_dir():
        raise ValueError(f"{option} {path}: is a folder, give a file name")
    if path.exists() and not force:
        raise ValueError(f"{option} {path}: the file exists; give --force to replace it")
    return path


def edited_text(source, changes: dict, header: list[str]) -> str:
    """The text of the TOML file ``source`` with ``changes`` applied, comments kept.

    Parameters
    ----------
    source : path
        The original file.
    changes : dict
        ``{parts: (value, comment)}``; ``parts`` a tuple of keys and array indices (e.g.
        ``("equipment", 0, "mount")``); a dict value replaces a whole table.
    header : list of str
        Comment lines put at the top of the file.
    """
    import tomlkit

    doc = tomlkit.parse(Path(source).read_text(encoding="utf-8-sig"))
    for parts, (value, comment) in changes.items():
        parent = doc
        for p in parts[:-1]:
            parent = parent[p]
        key = parts[-1]
        if isinstance(value, dict):
            item = tomlkit.table()
            item.comment(comment)
            for k, v in value.items():
                item.add(k, v)
            item.add(tomlkit.nl())
            if key in parent:
                del parent[key]
            parent.add(key, item)
        else:
            item = tomlkit.item(value)
            item.comment(comment)
            parent[key] = item
    lines = [f"# {h}" for h in header]
    text = "\n".join(lines) + "\n" + tomlkit.dumps(doc)
    tomllib.loads(text)  # what is written must read back
    return text
