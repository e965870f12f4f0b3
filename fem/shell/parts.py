"""A shell's K and M as sums over its panel groups, linear in each group's wall data.

Every stiffness term of a panel is proportional to E·t (membrane, transverse shear, drilling:
G = E/2(1+ν)) or to b·E·t³ (plate bending), and its mass to ρ·t (translations) or ρ·t³
(rotary inertia). With those parts assembled once per group, the shell's matrices for other
thicknesses, bending factors, moduli and densities are a weighted sum of sparse matrices: no
new mesh and no new assembly (:meth:`ShellParts.matrices`). The smeared density follows the
carbody mass over the walls' volume, as in :func:`carbody.fem.shell.assemble_shell`; lumped
masses stay as assembled.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from .assembly import panel_sum
from .geometry import ShellCarbody, Wall
from .model import ShellModel


def geometry_key(carbody: ShellCarbody) -> tuple:
    """What the mesh depends on: everything of the carbody but its walls and mass."""
    s = carbody.section
    return (carbody.length, s.vertices, s.groups, carbody.end_walls, carbody.openings, carbody.lumped)


@dataclass(frozen=True)
class ShellParts:
    """The per-group parts of an assembled shell (whole model, no symmetry conditions).

    Attributes
    ----------
    model : ShellModel
        The shell they were taken from.
    groups : tuple of str
        The panel groups.
    stiffness_et : dict of str to sparse
        Per group, the stiffness per unit E·t (membrane, shear, drilling) [N/m per Pa·m].
    stiffness_bet3 : dict of str to sparse
        Per group, the plate-bending stiffness per unit b·E·t³.
    mass_t, mass_t3 : dict of str to sparse
        Per group, the mass per unit ρ·t (translations) and per unit ρ·t³ (rotations).
    area_m2 : dict of str to float
        Per group, the wall area [m²] (openings cut).
    lumped : sparse
        The point masses' part of M [kg].
    """

    model: ShellModel
    groups: tuple
    stiffness_et: dict
    stiffness_bet3: dict
    mass_t: dict
    mass_t3: dict
    area_m2: dict
    lumped: sp.csr_matrix

    def density(self, carbody: ShellCarbody) -> float:
        """The smeared wall density [kg/m³] that carries ``carbody.mass`` on these walls."""
        if carbody.mass is None:
            return float(carbody.wall.density)
        return carbody.mass / sum(carbody.wall_of(g).thickness * self.area_m2[g] for g in self.groups)

    def matrices(self, carbody: ShellCarbody) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """(K, M) of ``carbody`` on this mesh: its walls and mass may differ from the model's,
        its geometry may not (a ``ValueError`` then: assemble it anew)."""
        if geometry_key(carbody) != geometry_key(self.model.carbody):
            raise ValueError("the carbody's geometry differs from the one these parts were assembled for")
        rho = self.density(carbody)
        K = M = None
        for g in self.groups:
            w = carbody.wall_of(g)
            if w.poisson_ratio != self.model.carbody.wall_of(g).poisson_ratio:
                raise ValueError(
                    f"the Poisson ratio of group {g!r} differs from the one these parts were assembled for"
                )
            E, t = w.youngs_modulus, w.thickness
            k = (E * t) * self.stiffness_et[g] + (w.bending_factor * E * t**3) * self.stiffness_bet3[g]
            m = (rho * t) * self.mass_t[g] + (rho * t**3) * self.mass_t3[g]
            K, M = (k, m) if K is None else (K + k, M + m)
        M = M + self.lumped
        return (K.tocsr(), M.tocsr()) if sp.issparse(K) else (K, M)

    def projected(self, V) -> ShellParts:
        """The parts projected on the columns of ``V`` (n_dofs, r): the same sums, of dense
        r × r matrices (Vᵀ P V), for a Ritz model of the shell (:meth:`matrices` then returns
        the reduced K and M)."""
        V = np.asarray(V)

        def proj(P):
            return V.T @ (P @ V)

        return replace(
            self,
            stiffness_et={g: proj(P) for g, P in self.stiffness_et.items()},
            stiffness_bet3={g: proj(P) for g, P in self.stiffness_bet3.items()},
            mass_t={g: proj(P) for g, P in self.mass_t.items()},
            mass_t3={g: proj(P) for g, P in self.mass_t3.items()},
            lumped=proj(self.lumped),
        )


def shell_parts(model: ShellModel) -> ShellParts:
    """The per-group parts of the assembled whole shell ``model`` (a generated
    :class:`ShellModel`, not the half model), as :class:`ShellParts`.

    Each group's panels are assembled again with unit walls: twice for the stiffness (bending
    factors 1 and 2 separate the bending part exactly), once for the mass."""
    if model.half:
        raise ValueError("the parts are taken from the whole shell, not the half model")
    if model.carbody is None:
        raise ValueError("the parts need a generated shell (a carbody), not an imported mesh")
    shape = model.stiffness.shape
    groups = tuple(dict.fromkeys(p.group for p in model.panels))
    et, bet3, mt, mt3, area = {}, {}, {}, {}, {}
    translation = np.zeros(shape[0], dtype=bool)
    translation[(np.arange(shape[0]) % 6) < 3] = True
    for g in groups:
        panels = [p for p in model.panels if p.group == g]
        nu = panels[0].wall.poisson_ratio
        k1, m1 = _group_matrices(panels, Wall(1.0, 1.0, nu, 1.0), shape)
        k2, _ = _group_matrices(panels, Wall(1.0, 1.0, nu, 2.0), shape)
        bet3[g] = (k2 - k1).tocsr()
        et[g] = (k1 - bet3[g]).tocsr()
        dt = sp.diags(translation.astype(float))
        mt[g] = (dt @ m1).tocsr()
        mt3[g] = (m1 - mt[g]).tocsr()
        area[g] = sum(float(np.sum(p.full.dx)) for p in panels)
    parts = ShellParts(model, groups, et, bet3, mt, mt3, area, sp.csr_matrix(shape))
    _, M = parts.matrices(model.carbody)
    lumped = (model.mass - M).tocsr()
    lumped.data[np.abs(lumped.data) <= 1e-12 * abs(model.mass).max()] = 0.0
    lumped.eliminate_zeros()
    return replace(parts, lumped=lumped)


def _group_matrices(panels, wall: Wall, shape):
    return panel_sum([replace(p, wall=wall) for p in panels], 1.0, shape[0] // 6)
