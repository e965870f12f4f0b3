"""Figures of the reports (matplotlib, no display needed)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig2(fig2, path, title=""):
    """Carbody-centre acceleration FRF: no equipment, rigid equipment, elastic equipment."""
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for frf, label, style in (
        (fig2.bare, "without equipment", "-"),
        (fig2.rigid, "rigid equipment", "--"),
        (fig2.elastic, "elastic equipment (original mount)", "-."),
    ):
        ax.plot(frf.f_hz, frf.magnitude("carbody_centre"), style, label=label)
    ax.set_xlim(0, 20)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("carbody-centre acceleration [(m/s²)/m]")
    ax.set_title(f"Fig. 2 — in-phase track input\n{title}", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend()
    _save(fig, path)


def frf_at_speed(frfs, output, path, speed_kmh, filters=None):
    """FRFs of one output per case at a speed; ``output`` is a name or {case: name}."""
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for case, frf in frfs.items():
        name = output[case] if isinstance(output, dict) else output
        ax.semilogy(frf.f_hz, frf.magnitude(name), label=f"{case}: {name}")
    if filters is not None:
        for k, f in enumerate(filters["carbody_bounce"]):
            ax.axvline(f, color="0.6", lw=0.8, ls=":", label="bounce filter" if k == 0 else None)
    ax.set_xlim(0, 25)
    ax.set_xlabel("frequency [Hz]")
    what = "carbody centre" if not isinstance(output, dict) else "equipment"
    ax.set_ylabel(f"{what} acceleration [(m/s²)/m]")
    ax.set_title(f"{what} FRF, time-lagged input at {speed_kmh:g} km/h, original mounts", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    _save(fig, path)


def refinement(study, path):
    """Log–log relative frequency error against element size, with the fitted rates."""
    fig, ax = plt.subplots(figsize=(6, 4.2))
    err = abs(study.rel_error)
    for k in range(err.shape[1]):
        ax.loglog(study.h, err[:, k], "o-", label=f"elastic mode {k + 1} (rate {study.rate[k]:.2f})")
    ax.set_xlabel("element size h [m]")
    ax.set_ylabel("|f − f_exact| / f_exact")
    ax.set_title("Euler–Bernoulli Hermite beam: free–free frequency convergence", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    _save(fig, path)
