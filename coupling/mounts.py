"""Equipment mounts: rigid, Kelvin–Voigt (spring ∥ damper) and three-element (spring ∥ Maxwell).

All values are totals over the mounts that carry one equipment unit; :class:`coupling.vehicle.
Equipment` knows how many mounts share them.

Three-element mount: the rubber spring k in parallel with a Maxwell branch, the damper c in
series with its own series stiffness k_b::

    k*(ω) = k + k_b·iωc / (k_b + iωc)

Limits: c → 0 gives k; c → ∞ gives k + k_b; k_b → ∞ gives the Kelvin–Voigt k + iωc.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import positive


class Mount:
    """Base class of the mount types."""

    def dynamic_stiffness(self, omega):
        """Complex dynamic stiffness k*(ω) [N/m] at circular frequencies ``omega`` [rad/s]."""
        raise NotImplementedError


@dataclass(frozen=True)
class Rigid(Mount):
    """Equipment fixed rigidly to the carbody: its mass moves with the carbody point."""

    def dynamic_stiffness(self, omega):
        return np.full(np.shape(omega), np.inf + 0j)


@dataclass(frozen=True)
class KelvinVoigt(Mount):
    """Spring k [N/m] in parallel with a viscous damper c [N s/m] (totals over the mounts)."""

    k: float
    c: float

    def __post_init__(self):
        object.__setattr__(self, "k", positive("KelvinVoigt.k", self.k, "N/m"))
        object.__setattr__(self, "c", positive("KelvinVoigt.c", self.c, "N s/m", allow_zero=True))

    def dynamic_stiffness(self, omega):
        return self.k + 1j * np.asarray(omega) * self.c


@dataclass(frozen=True)
class ThreeElement(Mount):
    """Spring k [N/m] in parallel with a damper c [N s/m] in series with a stiffness kb [N/m].

    Totals over the mounts. The Maxwell branch's inner node is a massless first-order state
    of the vehicle model.
    """

    k: float
    c: float
    kb: float

    def __post_init__(self):
        object.__setattr__(self, "k", positive("ThreeElement.k", self.k, "N/m"))
        object.__setattr__(self, "c", positive("ThreeElement.c", self.c, "N s/m"))
        object.__setattr__(self, "kb", positive("ThreeElement.kb", self.kb, "N/m"))

    def dynamic_stiffness(self, omega):
        iwc = 1j * np.asarray(omega) * self.c
        return self.k + self.kb * iwc / (self.kb + iwc)

    def equivalent_damping(self, omega):
        """c_eq(ω) = c / (1 + (ωc/k_b)²) [N s/m]: the Maxwell branch's viscous part."""
        return self.c / (1.0 + (np.asarray(omega) * self.c / self.kb) ** 2)

    def equivalent_stiffness(self, omega):
        """k_eq(ω) = k + k_b (ωc)² / (k_b² + (ωc)²) [N/m]."""
        wc = np.asarray(omega) * self.c
        return self.k + self.kb * wc**2 / (self.kb**2 + wc**2)
