"""Conventions the reports share: the frequency grid of the FRF tables and figures, and the
band of their peaks (defined with the vehicle model, :data:`carbody.coupling.model.frf.PEAK_BAND_HZ`)."""

from __future__ import annotations

import numpy as np

from carbody.coupling.model.frf import PEAK_BAND_HZ

#: FRF grid [Hz]: 0.1–30 Hz in 5 mHz steps (peaks are then refined by a parabola to ~1e-6).
F_HZ = np.arange(0.1, 30.0 + 1e-9, 0.005)

#: Fastest speed [km/h] a case may ask for: above every railway vehicle (the maglev record is 603 km/h).
MAX_SPEED_KMH = 700.0

__all__ = ["F_HZ", "MAX_SPEED_KMH", "PEAK_BAND_HZ"]

#: Version of the layout of every JSON output (``format_version``): raised when a key changes
#: its name or meaning; docs/outputs.md lists the keys of each file.
FORMAT_VERSION = 1


def worker_processes() -> int:
    """Processes a command may fork for work that splits (the H∞ table, a report's figures): 2
    on a Linux machine with at least two cores, 1 elsewhere or with ``CARBODY_PARALLEL=0``.

    Raises
    ------
    ValueError
        ``CARBODY_PARALLEL`` is set to anything but 0 or 1.
    """
    import os
    import sys

    text = os.environ.get("CARBODY_PARALLEL", "1")
    if text not in ("0", "1"):
        raise ValueError(
            f"CARBODY_PARALLEL = {text!r}: give 1 (worker processes, the default) or 0 (one process)"
        )
    if text == "0" or sys.platform != "linux":
        return 1
    return min(2, os.cpu_count() or 1)
