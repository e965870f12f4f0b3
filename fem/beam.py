"""Euler–Bernoulli carbody beam with scikit-fem Hermite elements.

The carbody is a free–free beam along ``x`` in [0, L] (x = L/2 + ξ, ξ measured from the carbody
centre toward the leading end). Bending stiffness EI and mass per length may vary piecewise;
lumped masses (equipment, end structures) may sit anywhere on the beam.

The degrees of freedom are the vertical displacement w and the slope w' at each node
(``ElementLineHermite``); :class:`BeamModel` carries sparse K, M and the operators that evaluate
w and w' at arbitrary axial positions, so that later stages never need scikit-fem.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp
from skfem import Basis, BilinearForm, ElementLineHermite, MeshLine, asm
from skfem.helpers import dd, ddot

from .inputs import positive

#: The most elements a beam model accepts. The condition number of K grows as n⁴: beyond ~400
#: elements round-off exceeds the discretisation error in the first bending frequency (measured
#: on the paper's carbody: 2e-8 at 64 elements, 1.8e-8 at 400, 1.4e-6 at 1000, 1.9e-4 at 4000).
MAX_ELEMENTS = 400


def check_elements(n_elements) -> int:
    """``n_elements`` as int, refusing what is not an integer in 1 … :data:`MAX_ELEMENTS`.

    Parameters
    ----------
    n_elements : int
        Number of beam elements.
    """
    if isinstance(n_elements, bool) or int(n_elements) != n_elements or n_elements < 1:
        raise ValueError(f"n_elements must be a positive integer, got {n_elements!r}")
    if n_elements > MAX_ELEMENTS:
        raise ValueError(
            f"n_elements = {n_elements} is above {MAX_ELEMENTS}: the stiffness matrix's condition number "
            "grows as n^4 and round-off would exceed the discretisation error (Hermite elements converge "
            "at rate 4: 64 elements give the first bending frequency to 2e-8)"
        )
    return int(n_elements)


@dataclass(frozen=True)
class BeamSegment:
    """A stretch of the beam with constant properties.

    Parameters
    ----------
    x_start, x_end : float
        Segment ends along the beam [m], 0 <= x_start < x_end <= L.
    bending_stiffness : float
        EI [N m²].
    mass_per_length : float
        Mass per unit length ρA [kg/m].
    """

    x_start: float
    x_end: float
    bending_stiffness: float
    mass_per_length: float

    def __post_init__(self):
        positive("bending_stiffness", self.bending_stiffness, "N m²")
        positive("mass_per_length", self.mass_per_length, "kg/m")
        if not (np.isfinite(self.x_start) and np.isfinite(self.x_end)) or not (self.x_start < self.x_end):
            raise ValueError(
                f"segment x_start must be below x_end (m), got x_start={self.x_start!r}, x_end={self.x_end!r}"
            )


@dataclass(frozen=True)
class LumpedMass:
    """A point mass [kg] rigidly attached at axial position ``x`` [m] (0 <= x <= L)."""

    x: float
    mass: float

    def __post_init__(self):
        positive("lumped mass", self.mass, "kg")


@dataclass(frozen=True)
class Beam:
    """Free–free Euler–Bernoulli carbody beam description.

    Parameters
    ----------
    length : float
        Beam length L [m].
    segments : tuple of BeamSegment
        Contiguous segments covering [0, L] exactly.
    lumped_masses : tuple of LumpedMass
        Point masses on the beam.

    Examples
    --------
    >>> beam = Beam.uniform(length=25.0, bending_stiffness=2.85e9, mass_per_length=874.0)
    >>> round(beam.total_mass)
    21850
    """

    length: float
    segments: tuple[BeamSegment, ...]
    lumped_masses: tuple[LumpedMass, ...] = field(default_factory=tuple)

    def __post_init__(self):
        positive("length", self.length, "m")
        if not self.segments:
            raise ValueError("a Beam needs at least one segment")
        segs = sorted(self.segments, key=lambda s: s.x_start)
        if abs(segs[0].x_start) > 1e-9 * self.length:
            raise ValueError(f"segments must start at x = 0 m, first starts at {segs[0].x_start} m")
        if abs(segs[-1].x_end - self.length) > 1e-9 * self.length:
            raise ValueError(f"segments must end at x = L = {self.length} m, last ends at {segs[-1].x_end} m")
        for a, b in itertools.pairwise(segs):
            if abs(a.x_end - b.x_start) > 1e-9 * self.length:
                raise ValueError(
                    f"segments must be contiguous: one ends at {a.x_end} m, the next starts at {b.x_start} m"
                )
        object.__setattr__(self, "segments", tuple(segs))
        for lm in self.lumped_masses:
            if not (0.0 <= lm.x <= self.length):
                raise ValueError(
                    f"lumped mass position x = {lm.x} m lies outside the beam [0, {self.length}] m"
                )

    @classmethod
    def uniform(cls, length, bending_stiffness, mass_per_length, lumped_masses=()):
        """A beam with constant EI [N m²] and ρA [kg/m] over its length [m]."""
        positive("length", length, "m")
        return cls(
            length=float(length),
            segments=(BeamSegment(0.0, float(length), bending_stiffness, mass_per_length),),
            lumped_masses=tuple(lumped_masses),
        )

    @property
    def breakpoints(self) -> np.ndarray:
        """Segment ends [m], including 0 and L."""
        return np.array([self.segments[0].x_start] + [s.x_end for s in self.segments])

    @property
    def total_mass(self) -> float:
        """Distributed plus lumped mass [kg]."""
        dist = sum((s.x_end - s.x_start) * s.mass_per_length for s in self.segments)
        return dist + sum(lm.mass for lm in self.lumped_masses)

    def segment_values(self, attr: str, x) -> np.ndarray:
        """The segments' ``attr`` (e.g. ``"bending_stiffness"``) at positions ``x`` [m],
        right-continuous at segment ends."""
        x = np.asarray(x, dtype=float)
        edges = self.breakpoints
        values = np.array([getattr(s, attr) for s in self.segments])
        idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(values) - 1)
        return values[idx]

    def bending_stiffness_at(self, x):
        """EI [N m²] at positions ``x`` [m] (right-continuous at segment ends)."""
        return self.segment_values("bending_stiffness", x)

    def mass_per_length_at(self, x):
        """ρA [kg/m] at positions ``x`` [m] (right-continuous at segment ends)."""
        return self.segment_values("mass_per_length", x)


@dataclass(frozen=True)
class BeamModel:
    """Assembled FE model of a :class:`Beam`.

    Attributes
    ----------
    beam : Beam
        The description it was built from.
    nodes : ndarray, shape (n_nodes,)
        Node positions x [m].
    stiffness, mass : scipy.sparse.csr_matrix
        K [N/m, N, N m] and M [kg, kg m, kg m²] on the DOF ordering ``w_0, w'_0, w_1, w'_1, ...``
        (node-interleaved; :attr:`w_dofs` and :attr:`slope_dofs` index them).
    """

    beam: Beam
    nodes: np.ndarray
    stiffness: sp.csr_matrix
    mass: sp.csr_matrix
    w_dofs: np.ndarray
    slope_dofs: np.ndarray
    kind: str = "euler-bernoulli-fe"

    @property
    def n_dofs(self) -> int:
        return self.stiffness.shape[0]

    @property
    def element_size(self) -> float:
        """Largest element length h [m]."""
        return float(np.max(np.diff(self.nodes)))

    def interpolation(self, x, derivative: int = 0) -> sp.csr_matrix:
        """Sparse operator that maps the DOF vector to w (or w') at positions ``x`` [m].

        Parameters
        ----------
        x : array_like
            Axial positions [m] within [0, L].
        derivative : {0, 1}
            0 for the displacement w, 1 for the slope w' [1/m per unit DOF].

        Returns
        -------
        scipy.sparse.csr_matrix, shape (len(x), n_dofs)
        """
        if derivative not in (0, 1):
            raise ValueError(f"derivative must be 0 or 1, got {derivative!r}")
        x, e, h, s = element_coordinates(self.nodes, x, self.beam.length)
        if derivative == 0:
            n = [
                1 - 3 * s**2 + 2 * s**3,
                h * (s - 2 * s**2 + s**3),
                3 * s**2 - 2 * s**3,
                h * (-(s**2) + s**3),
            ]
        else:
            n = [
                (-6 * s + 6 * s**2) / h,
                1 - 4 * s + 3 * s**2,
                (6 * s - 6 * s**2) / h,
                -2 * s + 3 * s**2,
            ]
        cols = [self.w_dofs[e], self.slope_dofs[e], self.w_dofs[e + 1], self.slope_dofs[e + 1]]
        rows = np.tile(np.arange(len(x)), 4)
        return sp.csr_matrix((np.concatenate(n), (rows, np.concatenate(cols))), shape=(len(x), self.n_dofs))


def element_coordinates(nodes, x, length):
    """Positions ``x`` [m] (checked to lie on a beam of ``length`` [m]) with their element index e
    among the sorted ``nodes`` [m], element length h [m] and local coordinate s ∈ [0, 1]."""
    x = np.atleast_1d(np.asarray(x, dtype=float))
    L = length
    if np.any(~np.isfinite(x)) or np.any(x < -1e-12 * L) or np.any(x > L * (1 + 1e-12)):
        bad = x[~np.isfinite(x) | (x < 0) | (x > L)]
        raise ValueError(f"positions {bad.tolist()} m lie outside the beam [0, {L}] m")
    e = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, len(nodes) - 2)
    h = nodes[e + 1] - nodes[e]
    return x, e, h, (x - nodes[e]) / h


@BilinearForm
def _bending(u, v, w):
    return w.EI * ddot(dd(u), dd(v))


@BilinearForm
def _inertia(u, v, w):
    return w.rhoA * u * v


def mesh_nodes(beam: Beam, n_elements: int) -> np.ndarray:
    """Uniform nodes x [m], with every segment end added so that EI and ρA jump only at nodes.

    Parameters
    ----------
    beam : Beam
    n_elements : int
        Uniform elements before the segment ends are added.
    """
    uniform = np.linspace(0.0, beam.length, n_elements + 1)
    nodes = np.union1d(uniform, beam.breakpoints)
    # merge nodes closer than 1e-9 L (a breakpoint that falls on a uniform node)
    keep = np.concatenate([[True], np.diff(nodes) > 1e-9 * beam.length])
    return nodes[keep]


def assemble_beam(beam: Beam, n_elements: int = 32) -> BeamModel:
    """Assemble K and M of a free–free :class:`Beam` with cubic Hermite elements.

    Parameters
    ----------
    beam : Beam
        The carbody beam.
    n_elements : int
        Number of uniform elements; segment ends are added as extra nodes. The Hermite element
        converges as h⁴ in frequency; 16–64 elements give 1e-5 to 1e-8 relative error, and
        beyond a few hundred elements the h⁻⁴ conditioning costs accuracy.

    Returns
    -------
    BeamModel
    """
    mesh = MeshLine(mesh_nodes(beam, check_elements(n_elements)))
    basis = Basis(mesh, ElementLineHermite())
    # properties at quadrature points; element-interior points never sit on a breakpoint
    xq = np.asarray(basis.global_coordinates())[0]
    K = asm(_bending, basis, EI=beam.bending_stiffness_at(xq))
    M = asm(_inertia, basis, rhoA=beam.mass_per_length_at(xq))
    model = BeamModel(
        beam=beam,
        nodes=mesh.p[0].copy(),
        stiffness=K.tocsr(),
        mass=M.tocsr(),
        w_dofs=basis.nodal_dofs[0].copy(),
        slope_dofs=basis.nodal_dofs[1].copy(),
    )
    if beam.lumped_masses:
        model = replace(model, mass=(M + lumped_mass_matrix(beam, model.interpolation)).tocsr())
    return model


def lumped_mass_matrix(beam: Beam, interpolation) -> sp.csr_matrix:
    """Σ m_i N(x_i)ᵀ N(x_i): the beam's lumped masses on the DOFs of any beam model.

    Parameters
    ----------
    beam : Beam
        With its ``lumped_masses`` (x [m], mass [kg]).
    interpolation : callable
        ``interpolation(x)`` → sparse (len(x), n_dofs) map from DOFs to the displacement w(x).
    """
    xs = np.array([lm.x for lm in beam.lumped_masses])
    ms = np.array([lm.mass for lm in beam.lumped_masses])
    N = interpolation(xs)
    return (N.T @ sp.diags(ms) @ N).tocsr()
