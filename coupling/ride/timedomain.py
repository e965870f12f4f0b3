"""Time-domain response of the vehicle model: exact discretisation with a first-order hold.

The state equation ṡ = A s + B₀ u + B₁ u̇ (Maxwell nodes included, see
:mod:`carbody.coupling.model.statespace`) is integrated exactly for wheelset inputs u that are linear between
samples (first-order hold, FOH; u̇ is then constant on each step)::

    s_{k+1} = Φ s_k + Γ_a u_k + Γ_b u_{k+1},   Φ = e^{A Δt}
    Γ_b = (Ψ₁ B₀ + Ψ₀ B₁)/Δt,   Γ_a = Ψ₀ B₀ − Γ_b,
    Ψ₀ = ∫₀^Δt e^{Aσ} dσ,   Ψ₁ = ∫₀^Δt e^{Aσ}(Δt − σ) dσ

(Φ, Ψ₀ and Ψ₁ from one matrix exponential of an augmented matrix). In the eigenbasis of A the
recurrence decouples into first-order filters η_{k+1} = e^{λΔt} η_k + g_k, which
``scipy.signal.lfilter`` runs over the whole record at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
from scipy.signal import lfilter

from carbody.reduction.budget import check_fits

from ..checks import positive
from ..model.assembly import VehicleModel
from ..model.frf import output_rows
from ..threads import single_threaded


@dataclass(frozen=True)
class TimeResponse:
    """Accelerations [m/s²] at named outputs.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
        Time [s].
    names : tuple of str
    acceleration : ndarray, shape (n_outputs, n_t)
    displacement : ndarray, shape (n_outputs, n_t)
        Displacement [m] of the same outputs.
    """

    t: np.ndarray
    names: tuple[str, ...]
    acceleration: np.ndarray
    displacement: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.names:
            raise KeyError(f"no output {name!r}; outputs are {self.names}")
        return self.acceleration[self.names.index(name)]

    @property
    def fs(self) -> float:
        return 1.0 / float(self.t[1] - self.t[0])

    def rms(self, name: str) -> float:
        """RMS acceleration [m/s²] of output ``name``."""
        a = self[name]
        return float(np.sqrt(np.mean(a**2)))


#: Longest lead-in [s] before a record starts: the settling of the slowest mode must fit in it.
MAX_SETTLE_S = 120.0
#: Number of time constants of the slowest pole left to decay in the lead-in (e^-5 < 1 %).
SETTLE_TIME_CONSTANTS = 5.0


def settle_time(model: VehicleModel, *, max_s: float = MAX_SETTLE_S) -> float:
    """Lead-in [s] for the free response of ``model`` to decay: 5 time constants of its slowest pole.

    Parameters
    ----------
    model : VehicleModel
    max_s : float
        Longest lead-in accepted [s].

    Raises
    ------
    ValueError
        When it exceeds ``max_s`` [s]: the message names the slowest mode (its dominant DOF),
        its decay rate and the time it needs, e.g. an undamped suspension or a very soft mount.
    """
    lam, V, _ = model.state_space.eigen
    k = int(np.argmin(-lam.real))
    rate = float(-lam[k].real)
    need = np.inf if rate <= 0 else SETTLE_TIME_CONSTANTS / rate
    if need > max_s:
        ss = model.state_space
        x = np.abs(ss.position @ V[:, k])[ss.massive] ** 2 * np.diag(model.M)[ss.massive]
        dof = model.dofs[ss.massive[int(np.argmax(x))]]
        raise ValueError(
            f"the slowest mode ({dof}, pole {lam[k].real:.3g}{lam[k].imag:+.3g}j 1/s) needs "
            f"{need:.3g} s to settle ({SETTLE_TIME_CONSTANTS:g} time constants); the lead-in is limited "
            f"to {max_s:g} s: give it damping (a suspension or mount with c = 0, or a very soft mount, "
            "does not settle)"
        )
    return need


def check_record_size(n_t: int, n_states: int, n_outputs: int) -> None:
    """Refuse a record whose arrays would exceed :func:`memory_budget_bytes`.

    Parameters
    ----------
    n_t : int
        Samples of the record.
    n_states : int
        First-order states of the model.
    n_outputs : int
        Output channels.
    """
    need = n_t * (16 * n_states + 8 * (4 + 2 * n_outputs) + 64)
    check_fits(
        f"a record of {n_t} samples with {n_states} states",
        need,
        "shorten the duration or lengthen the time step",
    )


class TimeSolver:
    """Exact FOH discretisation of a vehicle model at a fixed step, built once, run many times.

    Parameters
    ----------
    model : VehicleModel
    dt : float
        Time step [s].
    points : dict of str to float, optional
        Carbody output points ξ [m] (default: the carbody centre).
    equipment : True or sequence of str
        Equipment outputs (True: all units).

    Examples
    --------
    >>> solver = TimeSolver(model, dt=1e-3)               # doctest: +SKIP
    >>> res = solver.run(u)   # u: (4, n_t) wheelset displacements [m]  # doctest: +SKIP
    """

    @single_threaded
    def __init__(self, model: VehicleModel, dt: float, *, points=None, equipment=True):
        self.model = model
        self.dt = positive("dt", dt, "s")
        self.names, rows = output_rows(model, points, equipment)
        ss = model.state_space
        A, B0, B1 = ss.A, ss.B0, ss.B1
        n = A.shape[0]
        aug = np.zeros((3 * n, 3 * n))
        aug[:n, :n] = A * dt
        aug[:n, n : 2 * n] = np.eye(n) * dt
        aug[n : 2 * n, 2 * n :] = np.eye(n)
        E = la.expm(aug)
        Phi, Psi0, Psi1 = E[:n, :n], E[:n, n : 2 * n], E[:n, 2 * n :] * dt
        self.Phi = Phi
        self.Gamma_b = (Psi1 @ B0 + Psi0 @ B1) / dt
        self.Gamma_a = Psi0 @ B0 - self.Gamma_b
        lam, V, Vinv = ss.eigen
        # A is real: modal states come in conjugate pairs, s = V η = 2 Re(V₊ η₊) + V_r η_r,
        # so only the upper-half-plane poles (complex) and the real poles (real) are filtered
        tol = 1e-9 * np.abs(lam)
        up, real = lam.imag > tol, np.abs(lam.imag) <= tol
        if np.count_nonzero(up) * 2 + np.count_nonzero(real) != lam.size:
            raise ValueError("the state matrix has unpaired complex poles")
        self._pole_up, self._pole_real = np.exp(lam[up] * dt), np.exp(lam[real].real * dt)
        self._V_up, self._V_real = 2 * V[:, up], V[:, real].real
        G = np.hstack([self.Gamma_a, self.Gamma_b])
        self._G_up, self._G_real = Vinv[up] @ G, (Vinv[real] @ G).real
        # outputs: displacement = R P s; acceleration = R P_a ṡ (massive DOFs), ṡ = A s + B0 u + B1 u̇
        if np.any(np.abs(rows[:, model.massless]) > 0):
            raise ValueError("outputs must not involve the massless Maxwell nodes")
        self._disp = rows @ ss.position
        # acceleration of a massive DOF is the derivative of its velocity state
        sel = np.zeros((model.n_dofs, n))
        sel[ss.massive, ss.velocity_rows] = 1.0
        acc_rows = rows @ sel
        self._acc_A = acc_rows @ A
        self._acc_B0 = acc_rows @ B0
        self._acc_B1 = acc_rows @ B1
        # the outputs straight from the modal states: the state record itself (n states × n_t)
        # is never formed, only the few outputs (a 30-state model, 3 outputs: a tenth the work)
        self._acc_up, self._acc_real = self._acc_A @ self._V_up, self._acc_A @ self._V_real
        self._disp_up, self._disp_real = self._disp @ self._V_up, self._disp @ self._V_real

    @single_threaded
    def run(self, u: np.ndarray, *, method: str = "modal") -> TimeResponse:
        """Response to wheelset displacements ``u`` [m], shape (4, n_t), from rest (s = 0).

        ``method="modal"`` runs the decoupled filters (fast); ``"loop"`` the plain recurrence
        (a reference for tests and benchmarks).
        """
        u = np.asarray(u, dtype=float)
        if u.ndim != 2 or u.shape[0] != 4 or u.shape[1] < 2:
            raise ValueError(f"u must have shape (4, n_t) with n_t >= 2, got {u.shape}")
        if not np.all(np.isfinite(u)):
            raise ValueError("wheelset inputs contain NaN or infinite values")
        nt = u.shape[1]
        check_record_size(nt, self.Phi.shape[0], len(self.names))
        if method == "modal":
            uu = np.vstack([u[:, :-1], u[:, 1:]])  # (8, n_t - 1): u_k and u_{k+1}
            g_up, g_real = self._G_up @ uu, self._G_real @ uu
            eta_up = np.zeros((self._pole_up.size, nt), dtype=complex)
            eta_real = np.zeros((self._pole_real.size, nt))
            for i, p in enumerate(self._pole_up):
                eta_up[i, 1:] = lfilter([1.0], [1.0, -p], g_up[i])
            for i, p in enumerate(self._pole_real):
                eta_real[i, 1:] = lfilter([1.0], [1.0, -p], g_real[i])
            acc = (self._acc_up @ eta_up).real + self._acc_real @ eta_real
            disp = (self._disp_up @ eta_up).real + self._disp_real @ eta_real
        elif method == "loop":
            s = np.zeros((self.Phi.shape[0], nt))
            for k in range(nt - 1):
                s[:, k + 1] = self.Phi @ s[:, k] + self.Gamma_a @ u[:, k] + self.Gamma_b @ u[:, k + 1]
            acc, disp = self._acc_A @ s, self._disp @ s
        else:
            raise ValueError(f"method must be 'modal' or 'loop', got {method!r}")
        # u̇ of the FOH input: the mean of the slopes either side of each sample
        du = np.gradient(u, self.dt, axis=1)
        acc = acc + self._acc_B0 @ u + self._acc_B1 @ du
        t = np.arange(nt) * self.dt
        return TimeResponse(t, self.names, acc, disp)


def simulate(
    model: VehicleModel, profile, speed_m_s, duration, *, dt=1e-3, settle=None, points=None, equipment=True
):
    """Response to a track profile at constant speed.

    Parameters
    ----------
    model : VehicleModel
    profile : carbody.coupling.ride.track.Profile
    speed_m_s : float
        v [m/s].
    duration : float
        Length of the returned record [s].
    dt : float
        Time step [s] (1 kHz default).
    settle : float, optional
        Lead-in [s] simulated and discarded so that the start-up transient has decayed; default
        five time constants of the slowest mode, 5/min(−Re λ).
    points, equipment
        Outputs, as in :class:`TimeSolver`.
    """
    from .track import wheelset_inputs

    v = positive("speed", speed_m_s, "m/s")
    duration = positive("duration", duration, "s")
    lam = model.state_space.eigen[0]
    if settle is None:
        settle = 5.0 / float(np.min(-lam.real))
    n_settle = int(np.ceil(settle / dt))
    n = round(duration / dt) + 1
    t = np.arange(n_settle + n) * dt
    u = wheelset_inputs(profile, model.vehicle.wheelset_xi, v, t)
    res = TimeSolver(model, dt, points=points, equipment=equipment).run(u)
    keep = slice(n_settle, None)
    return TimeResponse(
        res.t[keep] - res.t[n_settle], res.names, res.acceleration[:, keep], res.displacement[:, keep]
    )
