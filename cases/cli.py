"""The ``carbody`` command line.

Sub-commands::

    carbody paper  [--case NAME|FILE] [--out DIR]
    carbody refine [VEHICLE] [--model eb|timoshenko|shell] [--levels N] [--start N] [--mesh-size H] [--out DIR]
    carbody modes  VEHICLE [--model eb|timoshenko|shell|analytical] [--n-modes N] [--elements N] [--mesh-size H] [--out DIR]
    carbody compare VEHICLE [--mesh-size H] [--elements N] [--out DIR]
    carbody ride   VEHICLE [--speeds 160:360:20] [--track fra5] [--duration 60] [--seed 1] [--out DIR]
    carbody sweep  STUDY [--executor serial|local|dask] [--scheduler ADDRESS] [--workers N] [--out DIR]
    carbody design VEHICLE [--equipment NAME] [--method closed-form|hinf|vehicle] [--speed KMH]
                   [--refined] [--out DIR]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from reduction.io import atomic_write

from .output import write_csv, write_json


def _cmd_paper(args) -> int:
    from .paper import reproduce

    t0 = time.perf_counter()
    summary = reproduce(args.out, case=args.case, progress=not args.quiet)
    f2 = summary["fig2"]
    print(f"case {summary['case']}: Fig. 2 peaks " + ", ".join(f"{k} {v:.3f}" for k, v in f2.items()))
    print(f"wrote {args.out}/report.md and figures in {time.perf_counter() - t0:.1f} s")
    return 0


def _cmd_refine(args) -> int:
    from .refine_cmd import refine

    result = refine(args.vehicle, args.model, args.levels, args.start, args.mesh_size, Path(args.out))
    for line in result["table"]:
        print(line)
    print(result["summary"])
    print(f"wrote {args.out}/refine.csv, refine.png, refine.json")
    return 0


def _cmd_modes(args) -> int:
    from .carbody_models import carbody_modes
    from .vehicle_file import load_vehicle

    case = load_vehicle(args.vehicle)
    basis, info = carbody_modes(
        case, args.model, n_modes=args.n_modes, n_elements=args.elements, mesh_size=args.mesh_size
    )
    out = Path(args.out)
    from reduction import export_vtu, save_modal_basis
    from reduction.io import export_uff

    save_modal_basis(basis, out / "modes.npz")
    export_uff(basis, out / "modes.uff")
    if "shell_model" in info:
        import meshio

        from fem.shell import shell_mesh

        ident, sm = info["identification"], info["shell_modes"]
        names = [f"mode_{k + 1}_{ident.labels[k]}_{ident.f_hz[k]:.3f}Hz" for k in range(ident.f_hz.size)]
        mesh = shell_mesh(info["shell_model"], sm.elastic_vectors, names)
        atomic_write(out / "modes.vtu", lambda p: meshio.write(p, mesh, file_format="vtu"))
        print(f"{'mode':>4} {'f [Hz]':>9} {'label':<13} {'beam':>5} {'KE_z':>5} {'MAC_w1':>6} {'score':>6}")
        for k in range(ident.f_hz.size):
            print(
                f"{k + 1:>4} {ident.f_hz[k]:>9.4f} {ident.labels[k]:<13} {ident.beam_fraction[k]:>5.2f} "
                f"{ident.ke[k, 2]:>5.2f} {ident.mac_vertical[k, 0]:>6.2f} {ident.score_vert1[k]:>6.3f}"
            )
        print(ident.verdict())
    else:
        export_vtu(basis, out / "modes.vtu")
        print(basis.describe())
    print(f"{args.model}: {info['dofs']} DOFs, {info['seconds']:.2f} s")
    print(f"wrote {out}/modes.npz, modes.vtu, modes.uff")
    return 0


def _cmd_compare(args) -> int:
    from .compare import compare

    result = compare(args.vehicle, Path(args.out), mesh_size=args.mesh_size, n_elements=args.elements)
    for name, m in result["models"].items():
        f = m["vert_bend_1_hz"]
        print(
            f"{name:<16} VERT-BEND-1 {'refused' if f is None else f'{f:8.4f} Hz'}  {m['dofs']:>7} DOFs  {m['seconds']:.2f} s"
        )
    print(f"wrote {args.out}/compare.json, compare.md, compare_frf.png, compare_mac.png")
    return 0


def _cmd_design(args) -> int:
    from .absorber import design_rows
    from .plots import schemes_at_speed
    from .vehicle_file import load_vehicle, speed_m_s

    case = load_vehicle(args.vehicle)
    v = case.vehicle
    if not v.equipment:
        raise ValueError(f"{case.path}: the vehicle has no equipment to design mounts for")
    name = args.equipment or v.equipment[0].name
    v.unit(name)
    speed = None if args.speed is None else speed_m_s(args.speed)
    rows, frfs, mr = design_rows(v, name, args.method, speed, refined=args.refined)
    out = Path(args.out)
    fields = sorted({k for r in rows for k in r}, key=lambda k: (k != "scheme", k != "method", k))

    result = {
        "case": case.name,
        "equipment": name,
        "method": args.method,
        "refined": args.refined,
        "speed_kmh": args.speed,
        "mass_ratio": {"phi": mr.phi, "mu": mr.mu, "mu_e": mr.mu_e, "mu_refined": mr.mu_refined},
        "target_mode_hz": mr.omega_r / (2 * np.pi),
        "designs": rows,
    }
    write_csv(out / "designs.csv", rows, fields)
    write_json(out / "designs.json", result)
    where = "in-phase input" if speed is None else f"{args.speed:g} km/h"
    for output, fname in (("carbody_centre", "design_carbody.png"), (name, "design_equipment.png")):
        atomic_write(
            out / fname,
            lambda p, o=output: schemes_at_speed(frfs, o, p, args.speed or 0, f"designs, {where}"),
        )
    print(
        f"{case.name}, equipment {name!r}: mu_e = {mr.mu_e:.4f}, mu' = {mr.mu_refined:.4f}, f_r = {mr.omega_r / 2 / np.pi:.3f} Hz"
    )
    print(
        f"{'scheme':<15} {'k [kN/m]':>9} {'kb [kN/m]':>10} {'c [kNs/m]':>10} {'gamma':>7} {'zeta':>7} {'carbody':>9} {'equipment':>10}"
    )
    for r in rows:
        kb = r.get("kb_per_mount_n_per_m")
        print(
            f"{r['scheme']:<15} {r.get('k_per_mount_n_per_m', float('nan')) / 1e3:>9.1f} "
            f"{'-' if kb is None else f'{kb / 1e3:.1f}':>10} {r.get('c_per_mount_ns_per_m', float('nan')) / 1e3:>10.2f} "
            f"{r.get('gamma', float('nan')):>7.4f} {r.get('zeta', float('nan')):>7.4f} "
            f"{r['carbody_centre_peak']:>9.1f} {r['carbody_centre_bending_band_peak']:>9.1f} {r['equipment_peak']:>10.1f}"
        )
    print(
        f"per-mount values ({v.unit(name).n_mounts} mounts); FRF peaks in (m/s²)/m, {where}: carbody centre "
        "and equipment in 4–20 Hz, carbody centre in the bending band 0.7–1.6 f_r"
    )
    print(f"wrote {out}/designs.csv, designs.json, design_carbody.png, design_equipment.png")
    return 0


def _cmd_ride(args) -> int:
    from . import ride
    from .vehicle_file import load_vehicle

    case = load_vehicle(args.vehicle)
    speeds = ride.parse_speeds(args.speeds)
    sweep = ride.run(
        case,
        speeds,
        args.track,
        args.duration,
        args.seed,
        designs=not args.no_designs,
        progress=not args.quiet,
        profile_csv=args.profile,
    )
    ride.write(sweep, args.out, case.name)
    print(
        f"{case.name}: {sweep.settings['spectrum']}, {args.duration:g} s"
        + ("" if args.profile else f", seed {args.seed}")
    )
    print(
        f"{'scheme':<15} {'km/h':>6} "
        + " ".join(f"{o[:14]:>15}" for o in sweep.outputs)
        + "   (RMS m/s² | Wz)"
    )
    for s in sweep.schemes:
        for i, v in enumerate(sweep.speeds_kmh):
            cells = " ".join(
                f"{sweep.values[s]['rms'][i, j]:>7.3f}|{sweep.values[s]['sperling'][i, j]:<7.3f}"
                for j in range(len(sweep.outputs))
            )
            print(f"{s:<15} {v:>6.0f} {cells}")
    if np.isfinite(sweep.method_agreement):
        print(f"time domain vs PSD method: largest RMS difference {100 * sweep.method_agreement:.2f} %")
    print(f"wrote {args.out}/ride.csv, ride.json, ride_rms.png, ride_sperling.png")
    return 0


def _cmd_sweep(args) -> int:
    from .executors import make_executor
    from .study import load_study, run_study, write_results

    study = load_study(args.study)
    out = Path(args.out or f"out/sweep/{study.name}")
    n_cases = len(study.cases())
    print(
        f"study {study.name}: {n_cases} cases ({' x '.join(f'{len(v)} {k}' for k, v in study.axes.items())}), executor {args.executor}"
    )
    try:
        with make_executor(args.executor, args.workers, args.scheduler) as ex:
            result = run_study(
                study, out, executor=ex, progress=not args.quiet, retry_failed=args.retry_failed
            )
    except KeyboardInterrupt:
        from .study import read_written

        done = len(read_written(out / "cases.jsonl"))
        print(
            f"carbody sweep: interrupted; {done} of {n_cases} cases are in {out}/cases.jsonl: run again to resume",
            file=sys.stderr,
        )
        return 130
    files = write_results(study, result, args.format)
    print(
        f"ran {result.ran} cases ({result.failed} failed), {result.skipped} already done, in {result.seconds:.1f} s; "
        f"wrote {', '.join(str(f) for f in files)}"
    )
    for r in result.rows:
        if r["status"] != "ok":
            print(f"  case {r['case_id']} failed: {r['error']}")
    return 0 if result.failed == 0 else 1


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="carbody",
        description="Vertical ride of a railway vehicle with a flexible carbody and "
        "underframe equipment on elastic mounts.",
    )
    sub = p.add_subparsers(dest="command", required=True)

    pp = sub.add_parser("paper", help="reproduce the seed paper's figures and tables")
    pp.add_argument("--case", default="paper_set_a", help="vehicle file or shipped case name")
    pp.add_argument("--out", default="out/paper", help="output folder (default out/paper)")
    pp.add_argument("--quiet", action="store_true", help="no progress bar")
    pp.set_defaults(func=_cmd_paper)

    pr = sub.add_parser("refine", help="mesh refinement study of the carbody model (eb, timoshenko, shell)")
    pr.add_argument("vehicle", nargs="?", default="paper_set_a", help="vehicle file or case name")
    pr.add_argument("--model", default="eb", help="eb, timoshenko or shell")
    pr.add_argument("--levels", type=int, default=4, help="number of refinement levels")
    pr.add_argument("--start", type=int, default=8, help="beam elements at the coarsest level")
    pr.add_argument(
        "--mesh-size", type=float, default=2.5, help="shell element size at the coarsest level [m]"
    )
    pr.add_argument("--out", default="out/refine", help="output folder")
    pr.set_defaults(func=_cmd_refine)

    pd = sub.add_parser("design", help="absorber designs for an equipment's mounts")
    pd.add_argument("vehicle", help="vehicle file or case name")
    pd.add_argument("--equipment", default=None, help="equipment name (default: the first)")
    pd.add_argument("--method", default="closed-form", help="closed-form, hinf or vehicle")
    pd.add_argument("--speed", type=float, default=None, help="speed [km/h] of the time-lagged input")
    pd.add_argument("--refined", action="store_true", help="free-free refinement (mu', reduced mass)")
    pd.add_argument("--out", default="out/design", help="output folder")
    pd.set_defaults(func=_cmd_design)

    pr2 = sub.add_parser("ride", help="RMS and Sperling over a speed range for each mount scheme")
    pr2.add_argument("vehicle", help="vehicle file or case name")
    pr2.add_argument("--speeds", default="160:360:20", help="km/h: start:stop:step or a comma list")
    pr2.add_argument("--track", default="fra5", help="fra1..fra6, german-low, german-high, china-ballastless")
    pr2.add_argument("--duration", type=float, default=60.0, help="record length [s]")
    pr2.add_argument("--seed", type=int, default=1, help="random seed of the track profile")
    pr2.add_argument(
        "--profile", default=None, help="measured profile CSV (distance_m, elevation_m) instead of --track"
    )
    pr2.add_argument("--no-designs", action="store_true", help="only the schemes of the vehicle file")
    pr2.add_argument("--quiet", action="store_true", help="no progress bar")
    pr2.add_argument("--out", default="out/ride", help="output folder")
    pr2.set_defaults(func=_cmd_ride)

    ps = sub.add_parser("sweep", help="run a parameter study (study file or shipped study name)")
    ps.add_argument("study", help="study TOML or a shipped study (ride_speed_seed, mesh_refinement)")
    ps.add_argument("--executor", default="local", help="serial, local (processes) or dask")
    ps.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    ps.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    ps.add_argument("--format", default="csv", help="results table: csv or parquet (needs pyarrow)")
    ps.add_argument("--retry-failed", action="store_true", help="run again the cases that failed")
    ps.add_argument("--quiet", action="store_true", help="no progress bar")
    ps.add_argument("--out", default=None, help="output folder (default out/sweep/<study name>)")
    ps.set_defaults(func=_cmd_sweep)

    pm = sub.add_parser("modes", help="carbody modes: table, NPZ, VTU and UFF files")
    pm.add_argument("vehicle", help="vehicle file or case name")
    pm.add_argument("--model", default="eb", help="eb (Hermite FE), timoshenko, shell or analytical")
    pm.add_argument("--n-modes", type=int, default=4, help="vertical modes to keep")
    pm.add_argument("--elements", type=int, default=32, help="beam elements (eb, timoshenko)")
    pm.add_argument("--mesh-size", type=float, default=0.625, help="shell element size [m]")
    pm.add_argument(
        "--mesh", default=None, help="shell from a quadrilateral mesh file (e.g. Gmsh .msh) via meshio"
    )
    pm.add_argument("--out", default="out/modes", help="output folder")
    pm.set_defaults(func=_cmd_modes)

    pc = sub.add_parser("compare", help="Euler–Bernoulli vs Timoshenko vs shell carbody")
    pc.add_argument("vehicle", help="vehicle file or case name (with a [carbody.section] table)")
    pc.add_argument("--mesh-size", type=float, default=0.625, help="shell element size [m]")
    pc.add_argument("--elements", type=int, default=32, help="beam elements")
    pc.add_argument("--out", default="out/compare", help="output folder")
    pc.set_defaults(func=_cmd_compare)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, KeyError, FileNotFoundError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"carbody {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"carbody {args.command}: interrupted; no partial files were left", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
