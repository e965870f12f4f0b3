"""Geometric filtering (wheelbase filtering) frequencies of the time-lagged track input.

With the four wheelsets at ±l_b ± l_w and one track profile, the symmetric carbody motions
(bounce, symmetric bending) are driven through cos(ωl_b/V)·cos(ωl_w/V) and the antisymmetric
ones (pitch) through sin(ωl_b/V)·cos(ωl_w/V). Their nulls are the filtering frequencies:

* carbody bounce / symmetric: f = (2n−1) V / (4 l_b)
* carbody pitch / antisymmetric: f = n V / (2 l_b)
* bogie bounce: f = (2n−1) V / (4 l_w)
* bogie pitch: f = n V / (2 l_w)
"""

from __future__ import annotations

import numpy as np

from ..checks import positive


def filter_frequencies(speed_m_s, bogie_half_distance, half_wheelbase, n_carbody=5, n_bogie=2):
    """Null frequencies [Hz] of the geometric filter at speed [m/s].

    Parameters
    ----------
    speed_m_s : float
        V [m/s], positive.
    bogie_half_distance, half_wheelbase : float
        l_b and l_w [m].
    n_carbody, n_bogie : int
        How many nulls to list for the carbody and the bogie.

    Returns
    -------
    dict of str to ndarray
        ``carbody_bounce``, ``carbody_pitch``, ``bogie_bounce``, ``bogie_pitch``.
    """
    v = positive("speed", speed_m_s, "m/s")
    lb = positive("bogie_half_distance", bogie_half_distance, "m")
    lw = positive("half_wheelbase", half_wheelbase, "m")
    nc = np.arange(1, int(n_carbody) + 1)
    nb = np.arange(1, int(n_bogie) + 1)
    return {
        "carbody_bounce": (2 * nc - 1) * v / (4 * lb),
        "carbody_pitch": nc * v / (2 * lb),
        "bogie_bounce": (2 * nb - 1) * v / (4 * lw),
        "bogie_pitch": nb * v / (2 * lw),
    }
