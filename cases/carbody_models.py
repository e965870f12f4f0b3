"""The carbody of a vehicle file as Euler–Bernoulli, Timoshenko or shell model, and its modes.

All three share the file's bending stiffness EI and mass: the section gives the shape of the
tube, and its equivalent wall modulus is E = EI / I_section, so the Timoshenko shear stiffness
κGA = G·A_s (G = E/2(1+ν), A_s the thin-wall shear area) and the shell walls follow from the
same data. The differences between the models are then shear deformation (Timoshenko) and
cross-section distortion (shell).
"""

from __future__ import annotations

import time

from fem import Beam, assemble_beam, assemble_timoshenko, timoshenko_uniform
from fem.sections import box_section, car_section
from fem.shell import ShellCarbody, Wall, assemble_shell
from reduction import ModalBasis, beam_modal_basis, euler_bernoulli_modes
from reduction.shell_modes import shell_modal_basis, solve_shell

from .vehicle_file import VehicleCase

MODELS = ("analytical", "eb", "timoshenko", "shell")


def section_of(case: VehicleCase):
    """(Section, SectionSpec) from the file's ``[carbody.section]``."""
    s = case.spec.carbody.section
    if s is None:
        raise ValueError(f"{case.path}: the Timoshenko and shell models need a [carbody.section] table")
    if s.shape == "box":
        sec = box_section(s.width_m, s.height_m, s.wall_thickness_m)
    else:
        sec = car_section(s.width_m, s.height_m, s.side_height_m, s.roof_width_m, s.wall_thickness_m)
    return sec, s


def beam_data(case: VehicleCase) -> dict:
    """Length [m], mass [kg], EI [N m²] and modal damping ratio of the file's carbody."""
    cb = case.spec.carbody
    return {
        "length": cb.length_m,
        "mass": cb.mass_kg,
        "EI": cb.bending_stiffness_n_m2,
        "zeta": cb.structural_damping_ratio,
    }


def timoshenko_beam(case: VehicleCase) -> Beam:
    """The file's carbody as a uniform Timoshenko beam with its section's shear area."""
    d = beam_data(case)
    sec, s = section_of(case)
    p = sec.properties()
    E = d["EI"] / p["second_moment_m4"]
    G = E / (2 * (1 + s.poisson_ratio))
    rho_a = d["mass"] / d["length"]
    return timoshenko_uniform(
        d["length"], d["EI"], G * p["shear_area_m2"], rho_a, rho_a * p["second_moment_m4"] / p["area_m2"]
    )


def shell_carbody(case: VehicleCase) -> ShellCarbody:
    """The file's carbody as a facet-shell tube with equivalent walls."""
    d = beam_data(case)
    sec, s = section_of(case)
    E = d["EI"] / sec.properties()["second_moment_m4"]
    wall = Wall(sec.thickness, E, s.poisson_ratio, s.wall_bending_factor)
    return ShellCarbody(d["length"], sec, wall, mass=d["mass"], end_walls=s.end_walls)


def carbody_modes(
    case: VehicleCase, model: str, *, n_modes=4, n_elements=32, mesh_size=0.625, points=None, mesh_file=None
):
    """Modes of the case's carbody with ``model``; returns (ModalBasis, info dict).

    ``info`` has ``dofs``, ``seconds`` (model build and modal solution) and, for the shell,
    ``identification`` (the ``ModeIdentification``) and ``shell_modes``. ``mesh_file`` (any
    quadrilateral mesh meshio reads, e.g. Gmsh ``.msh``) replaces the generated shell panels;
    the wall data still come from ``[carbody.section]``.
    """
    if model not in MODELS:
        raise ValueError(f"--model must be one of {MODELS}, got {model!r}")
    d = beam_data(case)
    points = dict(case.vehicle.carbody.modes.points if points is None else points)
    t0 = time.perf_counter()
    info = {}
    if model == "analytical":
        basis = euler_bernoulli_modes(
            d["length"], d["EI"], d["mass"] / d["length"], n_modes, points=points, damping_ratio=d["zeta"]
        )
        info["dofs"] = 0
    elif model == "eb":
        fe = assemble_beam(Beam.uniform(d["length"], d["EI"], d["mass"] / d["length"]), n_elements)
        basis = beam_modal_basis(fe, n_modes, points=points, damping_ratio=d["zeta"])
        info["dofs"] = fe.n_dofs
    elif model == "timoshenko":
        fe = assemble_timoshenko(timoshenko_beam(case), n_elements)
        basis = beam_modal_basis(fe, n_modes, points=points, damping_ratio=d["zeta"])
        info["dofs"] = fe.n_dofs
    else:
        if mesh_file is not None:
            import meshio

            from fem.shell import assemble_shell_mesh

            fe = assemble_shell_mesh(meshio.read(mesh_file), shell_carbody(case).wall, mass=d["mass"])
        else:
            fe = assemble_shell(shell_carbody(case), mesh_size)
        sm = solve_shell(fe, max(20, n_modes))
        info.update(dofs=fe.n_dofs, identification=sm.identification, shell_modes=sm, shell_model=fe)
        basis = shell_modal_basis(fe, sm, points=points, damping_ratio=d["zeta"])
        if basis.n_modes > n_modes:
            basis = basis.select(list(range(n_modes)))
    info["seconds"] = time.perf_counter() - t0
    return basis, info


def with_modes(case: VehicleCase, basis: ModalBasis):
    """The case's vehicle with other carbody modes."""
    from dataclasses import replace

    v = case.vehicle
    return replace(v, carbody=replace(v.carbody, modes=basis))
