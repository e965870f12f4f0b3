"""Vehicle files (TOML) → :class:`coupling.Vehicle`, with the carbody modes built as asked.

Units are in the key names (``mass_kg``, ``k_n_per_m``, ``speed_kmh``); speeds in km/h are
converted to m/s here, once. ``[carbody.modes] source`` chooses analytical Euler–Bernoulli
modes or Hermite FE modes: a one-line swap. Every error names the file, the field, the value
and the unit.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from coupling import (
    Bogie,
    Carbody,
    Equipment,
    KelvinVoigt,
    Rigid,
    Suspension,
    ThreeElement,
    Vehicle,
)
from reduction import ModalBasis, beam_modal_basis, euler_bernoulli_modes

KMH = 1 / 3.6  # m/s per km/h


@dataclass(frozen=True)
class VehicleCase:
    """A loaded vehicle file.

    Attributes
    ----------
    name, description : str
    vehicle : Vehicle
        With the carbody modes computed as the file asks.
    path : Path
    paper : dict
        The ``[paper]`` table (stated values for reports), as read.
    raw : dict
        The whole file, as read.
    alternatives : dict
        ``{scheme: {equipment name: mount}}`` from ``[equipment.alternatives.SCHEME]`` tables.
    """

    name: str
    description: str
    vehicle: Vehicle
    path: Path
    paper: dict = field(default_factory=dict)
    raw: dict = field(default_factory=dict)
    alternatives: dict = field(default_factory=dict)

    def schemes(self) -> dict:
        """``{"original": vehicle, NAME: vehicle with the NAME alternative mounts, ...}``."""
        out = {"original": self.vehicle}
        for scheme, mounts in self.alternatives.items():
            v = self.vehicle
            for unit, mount in mounts.items():
                v = v.with_mount(mount, unit)
            out[scheme] = v
        return out


def shipped_cases() -> list[str]:
    """Names of the vehicle files shipped in ``cases/vehicles``."""
    folder = resources.files("cases") / "vehicles"
    return sorted(p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml"))


def resolve(case: str | Path) -> Path:
    """A path to a vehicle file: an existing path, or the name of a shipped case."""
    p = Path(case)
    if p.is_file():
        return p
    shipped = resources.files("cases") / "vehicles" / f"{Path(str(case)).stem}.toml"
    if shipped.is_file():
        return Path(str(shipped))
    raise FileNotFoundError(
        f"no vehicle file {str(case)!r}; give a path or one of the shipped cases {shipped_cases()}"
    )


class _Table:
    """Field access on a TOML table with messages that name the file and the dotted field."""

    def __init__(self, data: dict, where: str, path: Path):
        if not isinstance(data, dict):
            raise ValueError(f"{path}: [{where}] must be a table")
        self.data, self.where, self.path = data, where, path

    def _name(self, key):
        return f"{self.where}.{key}" if self.where else key

    def table(self, key) -> _Table:
        if key not in self.data:
            raise ValueError(f"{self.path}: missing table [{self._name(key)}]")
        return _Table(self.data[key], self._name(key), self.path)

    def number(self, key, unit, default=None) -> float:
        if key not in self.data:
            if default is not None:
                return default
            raise ValueError(f"{self.path}: missing field {self._name(key)} ({unit})")
        v = self.data[key]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ValueError(f"{self.path}: {self._name(key)} must be a number of {unit}, got {v!r}")
        return float(v)

    def get(self, key, default=None):
        return self.data.get(key, default)


def _mount(t: _Table):
    kind = str(t.get("type", "")).lower().replace("_", "-")
    if kind == "rigid":
        return Rigid()
    if kind in ("kelvin-voigt", "kv"):
        return KelvinVoigt(t.number("k_n_per_m", "N/m"), t.number("c_ns_per_m", "N s/m"))
    if kind in ("three-element", "3e"):
        return ThreeElement(
            t.number("k_n_per_m", "N/m"),
            t.number("c_ns_per_m", "N s/m"),
            t.number("kb_n_per_m", "N/m"),
        )
    raise ValueError(
        f"{t.path}: {t.where}.type = {t.get('type')!r}; expected 'rigid', 'kelvin-voigt' or 'three-element'"
    )


def carbody_modes(cb: _Table, points: dict) -> ModalBasis:
    """The carbody modes the file's ``[carbody.modes]`` asks for, sampled at ``points``."""
    L = cb.number("length_m", "m")
    mass = cb.number("mass_kg", "kg")
    EI = cb.number("bending_stiffness_n_m2", "N m²")
    zeta = cb.number("structural_damping_ratio", "-", default=0.02)
    mt = cb.table("modes")
    n = int(mt.number("n_modes", "modes", default=1))
    source = str(mt.get("source", "analytical"))
    if L <= 0 or mass <= 0 or EI <= 0:
        raise ValueError(
            f"{cb.path}: carbody length_m, mass_kg and bending_stiffness_n_m2 must be positive "
            f"(got {L} m, {mass} kg, {EI} N m²)"
        )
    if source == "analytical":
        return euler_bernoulli_modes(L, EI, mass / L, n, points=points, damping_ratio=zeta)
    if source == "fem":
        from fem import Beam, assemble_beam

        n_el = int(mt.number("n_elements", "elements", default=32))
        model = assemble_beam(Beam.uniform(L, EI, mass / L), n_el)
        return beam_modal_basis(model, n, points=points, damping_ratio=zeta)
    raise ValueError(f"{cb.path}: carbody.modes.source = {source!r}; expected 'analytical' or 'fem'")


def load_vehicle(case: str | Path, *, modes: ModalBasis | None = None) -> VehicleCase:
    """Read a vehicle file (a path or a shipped case name).

    Parameters
    ----------
    case : str or Path
    modes : ModalBasis, optional
        Use these carbody modes instead of the ones the file asks for (e.g. loaded from an
        NPZ file or built from another model).

    Returns
    -------
    VehicleCase
    """
    path = resolve(case)
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    top = _Table(raw, "", path)
    meta = _Table(raw.get("case", {}), "case", path)
    cb = top.table("carbody")
    bg = top.table("bogie")
    lb = bg.number("half_distance_m", "m")
    lw = bg.number("half_wheelbase_m", "m")
    eq_tables = raw.get("equipment", [])
    if not isinstance(eq_tables, list):
        raise ValueError(f"{path}: equipment must be an array of tables [[equipment]]")
    eq_tables = [_Table(e, f"equipment[{i}]", path) for i, e in enumerate(eq_tables)]

    try:
        points = {"carbody_centre": 0.0, "secondary_1": lb, "secondary_2": -lb}
        for e in eq_tables:
            points[f"mount_{e.get('name', '?')}"] = e.number("xi_m", "m")
        L = cb.number("length_m", "m")
        bad = {k: v for k, v in points.items() if abs(v) > L / 2}
        if bad:
            raise ValueError(f"points outside the carbody (±{L / 2} m): {bad} m")
        basis = modes if modes is not None else carbody_modes(cb, points)
        mass = cb.number("mass_kg", "kg")
        J = cb.get("pitch_inertia_kg_m2", "uniform-beam")
        if J == "uniform-beam":
            J = mass * L**2 / 12.0
        else:
            J = cb.number("pitch_inertia_kg_m2", "kg m²")
        equipment = tuple(
            Equipment(
                name=str(e.get("name", f"equipment_{i + 1}")),
                mass=e.number("mass_kg", "kg"),
                xi=e.number("xi_m", "m"),
                mount=_mount(e.table("mount")),
                n_mounts=int(e.number("n_mounts", "mounts", default=4)),
            )
            for i, e in enumerate(eq_tables)
        )
        # alternative mounts: [equipment.alternatives.NAME] tables, one scheme per NAME
        alternatives = {}
        for e, unit in zip(eq_tables, equipment, strict=True):
            alt = e.get("alternatives", {})
            if not isinstance(alt, dict):
                raise ValueError(f"{e.where}.alternatives must be a table of mount tables")
            for scheme in alt:
                mount = _mount(_Table(alt[scheme], f"{e.where}.alternatives.{scheme}", path))
                alternatives.setdefault(str(scheme), {})[unit.name] = mount
        pri, sec = top.table("primary"), top.table("secondary")
        vehicle = Vehicle(
            carbody=Carbody(mass, J, L, basis),
            bogie=Bogie(bg.number("mass_kg", "kg"), bg.number("pitch_inertia_kg_m2", "kg m²")),
            primary=Suspension(
                pri.number("stiffness_n_per_m", "N/m"),
                pri.number("damping_ns_per_m", "N s/m"),
                "primary",
            ),
            secondary=Suspension(
                sec.number("stiffness_n_per_m", "N/m"),
                sec.number("damping_ns_per_m", "N s/m"),
                "secondary",
            ),
            bogie_half_distance=lb,
            half_wheelbase=lw,
            equipment=equipment,
            name=str(meta.get("name", path.stem)),
        )
    except (ValueError, TypeError) as exc:
        msg = str(exc)
        raise ValueError(msg if msg.startswith(str(path)) else f"{path}: {msg}") from None
    return VehicleCase(
        name=vehicle.name,
        description=str(meta.get("description", "")),
        vehicle=vehicle,
        path=path,
        paper=dict(raw.get("paper", {})),
        raw=raw,
        alternatives=alternatives,
    )


def speed_m_s(speed_kmh: float) -> float:
    """km/h → m/s, refusing speeds that are not positive."""
    if isinstance(speed_kmh, bool) or not isinstance(speed_kmh, int | float) or not speed_kmh > 0:
        raise ValueError(f"speed must be a positive number of km/h, got {speed_kmh!r}")
    return float(speed_kmh) * KMH
