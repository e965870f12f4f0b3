"""The memory budget of one computation: set by ``CARBODY_MEMORY_GB`` (default 8 GiB).

Large FE solves and long time-domain records estimate what they will allocate before they
allocate it and refuse, with the estimate and the budget, when it does not fit.
"""

from __future__ import annotations

import os

DEFAULT_GB = 8.0


def memory_budget_bytes() -> int:
    """The budget [bytes]: ``CARBODY_MEMORY_GB`` (a positive number of GiB) or 8 GiB."""
    text = os.environ.get("CARBODY_MEMORY_GB", str(DEFAULT_GB))
    try:
        gb = float(text)
    except ValueError:
        gb = -1.0
    if not gb > 0:
        raise ValueError(f"CARBODY_MEMORY_GB = {text!r}: give a positive number of GiB")
    return int(gb * 2**30)


def check_fits(what: str, need_bytes: float, advice: str) -> None:
    """Refuse ``what`` when ``need_bytes`` exceeds the budget; ``advice`` says what to change.

    Parameters
    ----------
    what : str
        The computation, for the message.
    need_bytes : float
        Its estimated working set [bytes].
    advice : str
        How to make it fit (coarser mesh, shorter record, ...).
    """
    budget = memory_budget_bytes()
    if need_bytes > budget:
        raise ValueError(
            f"{what} needs about {need_bytes / 2**30:.1f} GiB, above the budget of "
            f"{budget / 2**30:.1f} GiB (CARBODY_MEMORY_GB): {advice}"
        )


def release_freed_memory() -> None:
    """Hand the memory the allocator holds freed back to the system (glibc's ``malloc_trim``;
    nothing elsewhere). A shell assembly and a factorisation free gigabytes of temporaries that
    glibc keeps for reuse, and the eigen-solution's peak otherwise sits on top of them: 976k
    DOFs, 5.29 GB against 4.84 GB, in about 20 ms."""
    import ctypes
    import sys

    if not sys.platform.startswith("linux"):
        return
    try:
        ctypes.CDLL(None).malloc_trim(0)  # the C library this process runs on
    except (OSError, AttributeError):  # not glibc (musl has no malloc_trim)
        return
