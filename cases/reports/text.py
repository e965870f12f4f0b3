"""Numbers in report tables and console lines: one formatter for every report."""

from __future__ import annotations


def number(x, fmt: str = ".3f", scale: float = 1.0, missing: str = "–") -> str:
    """``x / scale`` in format ``fmt``, or ``missing`` where there is no value; a value that
    rounds to zero is written without a sign (a margin of -1e-12 is not a violation to show).

    Examples
    --------
    >>> number(2167.5e3, ".1f", 1e3), number(None), number(-1e-12)
    ('2167.5', '–', '0.000')
    """
    if x is None:
        return missing
    text = format(x / scale, fmt)
    return text[1:] if text.startswith("-") and float(text) == 0 else text
