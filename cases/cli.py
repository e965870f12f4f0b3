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
    carbody design VEHICLE --method band [--speeds 200:350:25] [--track NAME] [--objective NAME]
                   [--robust] [--pareto-points N] [--pareto-measure acceleration|stroke] [--out DIR]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from cases.reports.output import OutputFolder, write_csv, write_json
from reduction.io import atomic_write


def _file_note(vehicle, command: str) -> None:
    """The note on the tables ``command`` leaves unread, from the file alone (no solve)."""
    from cases.build.vehicle_file import read_vehicle_file

    _note_unused(read_vehicle_file(vehicle)[1], command)


def _cmd_paper(args) -> int:
    from cases.analyses.paper import reproduce

    _file_note(args.case, "paper")
    t0 = time.perf_counter()
    with OutputFolder(args.out) as tmp:
        summary = reproduce(
            tmp,
            case=args.case,
            progress=not args.quiet,
            carbody_model=args.carbody_model,
            modes_file=args.modes,
        )
    _print_file_report(summary["carbody_model"].get("file"))
    f2 = summary["fig2"]
    print(f"case {summary['case']}: Fig. 2 peaks " + ", ".join(f"{k} {v:.3f}" for k, v in f2.items()))
    print(f"wrote {args.out}/report.md and figures in {time.perf_counter() - t0:.1f} s")
    return 0


def _cmd_refine(args) -> int:
    from cases.analyses.refine import refine

    _file_note(args.vehicle, "refine")
    with OutputFolder(args.out) as tmp:
        result = refine(args.vehicle, args.model, args.levels, args.start, args.mesh_size, tmp, args.symmetry)
    for line in result["table"]:
        print(line)
    print(result["summary"])
    print(f"wrote {args.out}/refine.csv, refine.png, refine.json")
    return 0


def _cmd_modes(args) -> int:
    from cases.build.carbody_models import carbody_modes
    from cases.build.vehicle_file import read_vehicle_file

    path, spec = read_vehicle_file(args.vehicle)  # the modes are computed once, below
    name = spec.case.name or path.stem
    _note_unused(spec, "modes")
    model = args.model or spec.carbody.modes.source
    if args.mesh is not None:
        if model != "shell":
            raise ValueError(f"--mesh {args.mesh}: a mesh file is used only with the shell (--model shell)")
        if not Path(args.mesh).is_file():
            raise FileNotFoundError(f"--mesh {args.mesh}: no such file")
    unused = {
        "--elements": (args.elements, ("eb", "timoshenko")),
        "--mesh-size": (args.mesh_size, ("shell",)),
    }
    unused.update({"--symmetry": (args.symmetry, ("shell",))})
    for option, (value, models) in unused.items():
        if value is not None and model not in models:
            raise ValueError(f"{option}: not used by the {model} model (only by {', '.join(models)})")
    basis, info = carbody_modes(
        spec,
        path,
        args.model,
        n_modes=args.n_modes,
        n_elements=args.elements,
        mesh_size=args.mesh_size,
        symmetry=args.symmetry,
        mesh_file=args.mesh,
        progress=not args.quiet,
    )
    with OutputFolder(args.out) as tmp:
        pngs = _write_modes(tmp, basis, info, f"{name}, {model}")
    if "shell_model" in info:
        ident = info["identification"]
        print(f"{'mode':>4} {'f [Hz]':>9} {'label':<13} {'beam':>5} {'KE_z':>5} {'MAC_w1':>6} {'score':>6}")
        for k in range(ident.f_hz.size):
            print(
                f"{k + 1:>4} {ident.f_hz[k]:>9.4f} {ident.labels[k]:<13} {ident.beam_fraction[k]:>5.2f} "
                f"{ident.ke[k, 2]:>5.2f} {ident.mac_vertical[k, 0]:>6.2f} {ident.score_vert1[k]:>6.3f}"
            )
        print(ident.verdict())
        from cases.build.carbody_models import discretisation_notes

        for note in discretisation_notes(basis):
            print(note)
    else:
        print(basis.describe())
    source = f" from {args.mesh}" if args.mesh else ""
    print(f"{model}{source}: {info['dofs']} DOFs, {info['seconds']:.2f} s")
    print(f"wrote {args.out}/modes.npz, modes.vtu, modes.uff" + "".join(f", {p}" for p in pngs))
    return 0


def _write_modes(out: Path, basis, info, title: str = "") -> list[str]:
    """modes.npz, modes.uff, modes.vtu and, for the shell, a PNG of each kept mode's deformed
    shape; returns the PNG names."""
    from reduction import export_vtu, save_modal_basis
    from reduction.io import export_uff

    save_modal_basis(basis, out / "modes.npz")
    export_uff(basis, out / "modes.uff")
    if "shell_model" not in info:
        export_vtu(basis, out / "modes.vtu")
        return []
    import meshio

    from cases.reports.plots import shell_mode_shape
    from fem.shell import shell_mesh

    ident, sm = info["identification"], info["shell_modes"]
    names = [f"mode_{k + 1}_{ident.labels[k]}_{ident.f_hz[k]:.3f}Hz" for k in range(ident.f_hz.size)]
    mesh = shell_mesh(info["shell_model"], sm.elastic_vectors, names)
    atomic_write(out / "modes.vtu", lambda p: meshio.write(p, mesh, file_format="vtu"))
    pngs = []
    for k, label in zip(basis.source.get("modes", []), basis.labels, strict=False):
        png = f"mode_{label}.png"
        atomic_write(
            out / png,
            lambda p, k=k, label=label: shell_mode_shape(
                mesh, names[k], p, f"{title}: {label}, {ident.f_hz[k]:.3f} Hz"
            ),
        )
        pngs.append(png)
    return pngs


def _cmd_compare(args) -> int:
    from cases.analyses.compare import compare

    _file_note(args.vehicle, "compare")
    with OutputFolder(args.out) as tmp:
        result = compare(
            args.vehicle, tmp, mesh_size=args.mesh_size, n_elements=args.elements, progress=not args.quiet
        )
    for name, m in result["models"].items():
        if m.get("refused"):
            print(f"{name:<16} refused: {m['refused']}")
            continue
        f, p = m["vert_bend_1_hz"], m["frf_300kmh"]
        print(
            f"{name:<16} VERT-BEND-1 {f:8.4f} Hz  mu_e {m['mu_e']:.4f}  {m['dofs']:>7} DOFs  {m['seconds']:.2f} s  "
            f"carbody-centre peak {p['original']['carbody_centre']['peak']:.1f} -> "
            f"{p['three_element']['carbody_centre']['peak']:.1f} (m/s²)/m with its three-element design"
        )
    for note in result["models"].get("shell", {}).get("discretisation_notes", []):
        print(f"shell: {note}")
    o = result.get("openings")
    if o and o.get("change_vs_closed_converged") is not None:
        print(
            f"openings: VERT-BEND-1 {o['change_vs_closed']:+.1%} against the closed shell at this mesh, "
            f"{o['change_vs_closed_converged']:+.1%} from the estimated converged frequencies"
        )
    refused = [n for n, m in result["models"].items() if m.get("refused")]
    if refused:
        print(f"refused: {', '.join(refused)}; the other models ran")
    print(f"wrote {args.out}/compare.json, compare.md, compare_frf.png, compare_mac.png")
    return 0


_BAND_ONLY = (
    "speeds",
    "track",
    "objective",
    "seed",
    "robust",
    "global_iterations",
    "pareto_points",
    "pareto_measure",
    "duration",
)
_SINGLE_ONLY = ("equipment", "speed", "refined", "write_scheme")


def _check_design_options(args) -> None:
    """Refuse an option the chosen design method would not use."""
    band = args.method == "band"
    unused = [o for o in (_SINGLE_ONLY if band else _BAND_ONLY) if getattr(args, o) not in (None, False)]
    if unused:
        names = ", ".join("--" + o.replace("_", "-") for o in unused)
        what = (
            "--method band designs every unit with [equipment.bounds]"
            if band
            else "they belong to --method band"
        )
        raise ValueError(f"{names}: not used by --method {args.method} ({what})")


def _cmd_design_band(args) -> int:
    from cases.analyses.band_design import BandSettings, console_lines, run_band, write_outputs
    from cases.analyses.ride import parse_speeds
    from cases.inputs.schema import MAX_DURATION_S

    case = _load(args, args.vehicle)
    defaults = BandSettings(speeds_kmh=())
    given = {k: getattr(args, k) for k in _BAND_ONLY if getattr(args, k) not in (None, False)}
    given["duration_s"] = given.pop("duration", defaults.duration_s)
    settings = BandSettings(speeds_kmh=tuple(parse_speeds(given.pop("speeds", "200:350:25"))), **given)
    if not 0 <= settings.global_iterations <= 1000:
        raise ValueError(f"--global-iterations {settings.global_iterations}: give 0 to 1000 generations")
    if not 0 <= settings.pareto_points <= 50:
        raise ValueError(f"--pareto-points {settings.pareto_points}: give 0 to 50 points")
    if settings.pareto_points == 1:
        raise ValueError("--pareto-points: give 0 (no trade-off) or at least 2 points")
    if not 0 < settings.duration_s <= MAX_DURATION_S:
        raise ValueError(
            f"--duration {settings.duration_s:g} s: the time-domain check needs a record of 0 to {MAX_DURATION_S:g} s"
        )
    band = run_band(case, settings, progress=not args.quiet)
    with OutputFolder(args.out) as out:
        write_outputs(out, case, band, settings)
    if args.write_vehicle:
        from cases.build.vehicle_file import write_vehicle_file

        write_vehicle_file(
            case,
            args.write_vehicle,
            band["_design"].mounts,
            f"{case.name} with the mounts of 'carbody design --method band' ({settings.objective}, "
            f"{settings.speeds_kmh[0]:g}-{settings.speeds_kmh[-1]:g} km/h, {settings.track}{', robust' if settings.robust else ''}) [D]",
            force=args.force,
        )
    for line in console_lines(case.name, band):
        print(line)
    print(f"wrote {args.out}/designs.json, band.csv, band.md and figures")
    if args.write_vehicle:
        print(f"wrote {args.write_vehicle} (the vehicle with the band-designed mounts)")
    if not band["feasible"]:
        print("no design within the bounds meets every limit (see the margins above)", file=sys.stderr)
        return 1
    return 0


def _cmd_design(args) -> int:
    from cases.analyses.absorber_tables import design_rows
    from cases.build.vehicle_file import describe_carbody_model, speed_m_s
    from cases.reports.plots import schemes_at_speed

    _check_design_options(args)
    if args.force and not args.write_vehicle:
        raise ValueError("--force: used only with --write-vehicle")
    if args.write_vehicle:  # refused before the design runs, not after
        from cases.build.vehicle_file import resolve
        from cases.inputs.toml_edit import check_target

        check_target(args.write_vehicle, resolve(args.vehicle), args.force)
    if args.method == "band":
        return _cmd_design_band(args)
    args.write_scheme = args.write_scheme or "three_element"
    case = _load(args, args.vehicle)
    v = case.vehicle
    if not v.equipment:
        raise ValueError(f"{case.path}: the vehicle has no equipment to design mounts for")
    name = args.equipment or v.equipment[0].name
    v.unit(name)
    speed = None if args.speed is None else speed_m_s(args.speed)
    rows, frfs, mr = design_rows(v, name, args.method, speed, refined=args.refined)
    fields = sorted({k for r in rows for k in r}, key=lambda k: (k != "scheme", k != "method", k))

    result = {
        "case": case.name,
        "equipment": name,
        "method": args.method,
        "refined": args.refined,
        "speed_kmh": args.speed,
        "mass_ratio": {"phi": mr.phi, "mu": mr.mu, "mu_e": mr.mu_e, "mu_refined": mr.mu_refined},
        "target_mode_hz": mr.omega_r / (2 * np.pi),
        "carbody_model": describe_carbody_model(case),
        "designs": rows,
    }
    where = "in-phase input" if speed is None else f"{args.speed:g} km/h"
    with OutputFolder(args.out) as out:
        write_csv(
            out / "designs.csv",
            [{**r, "worse_than_original": ";".join(r["worse_than_original"])} for r in rows],
            fields,
        )
        write_json(out / "designs.json", result)
        for output, fname in (("carbody_centre", "design_carbody.png"), (name, "design_equipment.png")):
            atomic_write(
                out / fname,
                lambda p, o=output: schemes_at_speed(frfs, o, p, args.speed, f"{case.name}: mount designs"),
            )
    if args.write_vehicle:
        from cases.build.vehicle_file import write_vehicle_file

        row = next(r for r in rows if r["scheme"] == args.write_scheme)
        mount = _mount_from_row(args.write_scheme, row)
        write_vehicle_file(
            case,
            args.write_vehicle,
            {name: mount},
            f"{case.name} with the {args.write_scheme} mounts of equipment {name!r} designed by "
            f"'carbody design --method {args.method}{' --refined' if args.refined else ''}' [D]",
            force=args.force,
        )
    print(
        f"{case.name}, equipment {name!r}: mu_e = {mr.mu_e:.4f}, mu' = {mr.mu_refined:.4f}, f_r = {mr.omega_r / 2 / np.pi:.3f} Hz"
    )
    print(
        f"{'scheme':<15} {'k [kN/m]':>9} {'kb [kN/m]':>10} {'c [kNs/m]':>10} {'gamma':>7} {'zeta':>7} "
        f"{'carbody':>9} {'bend band':>9} {'equipment':>10}"
    )
    for r in rows:
        kb = r.get("kb_per_mount_n_per_m")
        print(
            f"{r['scheme']:<15} {r.get('k_per_mount_n_per_m', float('nan')) / 1e3:>9.1f} "
            f"{'-' if kb is None else f'{kb / 1e3:.1f}':>10} {r.get('c_per_mount_ns_per_m', float('nan')) / 1e3:>10.2f} "
            f"{r.get('gamma', float('nan')):>7.4f} {r.get('zeta', float('nan')):>7.4f} "
            f"{r['carbody_centre_peak']:>9.1f} {r['carbody_centre_bending_band_peak']:>9.1f} {r['equipment_peak']:>10.1f}"
            + (
                f"  WORSE than the original at: {', '.join(r['worse_than_original'])}"
                if r["worse_than_original"]
                else ""
            )
        )
    print(
        f"per-mount values ({v.unit(name).n_mounts} mounts); FRF peaks in (m/s²)/m, {where}: carbody centre "
        "and equipment in 4–20 Hz, carbody centre in the bending band 0.7–1.6 f_r"
    )
    print(f"wrote {args.out}/designs.csv, designs.json, design_carbody.png, design_equipment.png")
    if args.write_vehicle:
        print(f"wrote {args.write_vehicle} (the vehicle with the {args.write_scheme} mounts)")
    return 0


def _load(args, vehicle):
    """The vehicle with the carbody model of ``--carbody-model`` or ``--modes`` if given."""
    from cases.build.vehicle_file import load_vehicle

    case = load_vehicle(vehicle, carbody_model=args.carbody_model, modes_file=args.modes)
    _print_file_report(case.modes_info.get("file_report"))
    _note_unused(
        case.spec, args.command + (" --method band" if getattr(args, "method", None) == "band" else "")
    )
    return case


def _note_unused(spec, command: str) -> None:
    from cases.build.vehicle_file import unused_note

    note = unused_note(spec, command)
    if note:
        print(f"note: {note}")


def _print_file_report(report) -> None:
    """Which modes of a modal-data file were kept and which dropped, and why."""
    if not report:
        return
    print(f"carbody modes from {report['path']} ({report['units']}):")
    for m in report["modes"]:
        measures = (
            f" (beam fraction {m['beam_fraction']:.2f}, KE_z {m['ke_z']:.2f})" if "beam_fraction" in m else ""
        )
        print(
            f"  {m['f_hz']:9.3f} Hz {m['label']}{measures}: {'kept' if m['kept'] else 'dropped, ' + m['why']}"
        )
    if report.get("centre_line_stations"):
        print(
            "  the file has no left/right values for "
            + ", ".join(report["centre_line_stations"])
            + ": their centre-line values are used"
        )


def _mount_from_row(kind: str, row: dict):
    from coupling import KelvinVoigt, ThreeElement

    if kind == "kelvin_voigt":
        return KelvinVoigt(row["k_total_n_per_m"], row["c_total_ns_per_m"])
    return ThreeElement(row["k_total_n_per_m"], row["c_total_ns_per_m"], row["kb_total_n_per_m"])


def _cmd_ride(args) -> int:
    from cases.analyses import ride
    from cases.build.vehicle_file import describe_carbody_model

    case = _load(args, args.vehicle)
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
    with OutputFolder(args.out) as tmp:
        ride.write(sweep, tmp, case.name, describe_carbody_model(case))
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
    from cases.analyses.executors import make_executor
    from cases.analyses.study import load_study, run_study, write_results

    study = load_study(args.study, carbody_model=args.carbody_model, modes_file=args.modes)
    _file_note(study.vehicle, "sweep")
    out = Path(args.out or f"out/sweep/{study.name}")
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / ".carbody-write-test").touch()
        (out / ".carbody-write-test").unlink()
    except OSError as exc:
        raise ValueError(f"--out {out}: cannot write there ({exc.strerror})") from None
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
        from cases.analyses.study import read_written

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


def _cmd_calibrate(args) -> int:
    from cases.analyses.calibration import Calibration, verdict, write_outputs

    cal = Calibration(args.file)
    result = cal.fit(progress=not args.quiet)
    with OutputFolder(args.out) as tmp:
        write_outputs(cal, result, tmp)
    if not result.met:  # the failure first
        print(f"carbody calibrate: {verdict(cal, result)}", file=sys.stderr)
    print(f"{cal.name}: {verdict(cal, result)}")
    print(
        f"{cal.name}: {len(result.parameters)} parameters, {result.evaluations} evaluations, "
        f"{result.local_fits} local fit(s), {result.seconds:.2f} s"
    )
    for p, v in result.parameters.items():
        bound = "  (at its bound)" if v["at_bound"] else ""
        print(f"  {p:<44} {v['start']:>12.6g} -> {v['fitted']:>12.6g}{bound}")
    for t in result.targets:
        if t["kind"] == "frf":
            print(f"  {t['what']:<60} RMS log error {t['start']:.4f} -> {t['achieved']:.4f}")
        else:
            print(
                f"  {t['what']:<60} {t['target']:>8g} Hz: {t['achieved']:.6f} Hz ({100 * t['residual_rel']:+.2e} %)"
            )
    if result.unpinned:
        print("  not pinned by the targets: " + ", ".join(result.unpinned))
    print(f"wrote {args.out}/calibration.json, calibration.md, calibration.png, vehicle.toml")
    return 0 if result.met else 1


def _cmd_check(args) -> int:
    from cases.analyses.check import check

    kind, lines = check(args.file)
    print(f"{args.file}: a valid {kind} file; resolved values (unit, provenance tag):")
    for line in lines:
        print("  " + line)
    return 0


def carbody_options(parser) -> None:
    """``--carbody-model`` and ``--modes``: the carbody's modes instead of the vehicle file's."""
    from cases.build.carbody_models import MODELS

    g = parser.add_mutually_exclusive_group()
    g.add_argument(
        "--carbody-model",
        default=None,
        choices=MODELS,
        help="carbody model instead of the vehicle file's [carbody.modes] source (FE modes come from "
        "the modal cache, CARBODY_CACHE_DIR or the user cache folder)",
    )
    g.add_argument(
        "--modes", default=None, metavar="FILE", help="carbody modes from a modal-data file (NPZ or UFF)"
    )


OUT_POLICY = (
    "Outputs go to a temporary folder and move into --out DIR when the run succeeds (an "
    "interrupted or failed run leaves the previous outputs). DIR must be new, empty or written by "
    "an earlier carbody run: its manifest (.carbody-output) lists the files carbody wrote, and only "
    "those are replaced; any other file there is kept, and a file of the user's is never overwritten."
)


class _Formatter(argparse.ArgumentDefaultsHelpFormatter):
    """Defaults in the help, except where the help says its own default or there is none."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text or action.default in (None, False, argparse.SUPPRESS):
            return text
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    from cases.build.carbody_models import MODELS
    from cases.inputs.schema import TRACKS
    from coupling.absorber.band import OBJECTIVES
    from coupling.absorber.tuning import KINDS

    fmt = _Formatter
    p = argparse.ArgumentParser(
        prog="carbody",
        description="Vertical ride of a railway vehicle with a flexible carbody and "
        "underframe equipment on elastic mounts. Exit codes: 0 done, 1 the run failed, "
        "2 bad input, 130 interrupted.",
        formatter_class=fmt,
    )
    p.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = p.add_subparsers(dest="command", required=True)

    def command(name, help_text, func, out=None):
        sp = sub.add_parser(
            name,
            help=help_text,
            description=help_text,
            formatter_class=fmt,
            epilog=OUT_POLICY if out else None,
        )
        sp.set_defaults(func=func)
        if out:
            sp.add_argument("--out", default=out, help="output folder")
        return sp

    pp = command("paper", "reproduce the seed paper's figures and tables", _cmd_paper, "out/paper")
    pp.add_argument("--case", default="paper_set_a", help="vehicle file or shipped case name")
    pp.add_argument("--quiet", action="store_true", help="no progress bar")
    carbody_options(pp)

    pr = command("refine", "mesh refinement study of the carbody model", _cmd_refine, "out/refine")
    pr.add_argument("vehicle", nargs="?", default="paper_set_a", help="vehicle file or case name")
    pr.add_argument("--model", default="eb", choices=("eb", "timoshenko", "shell"), help="carbody model")
    pr.add_argument("--levels", type=int, default=4, help="number of refinement levels")
    pr.add_argument("--start", type=int, default=8, help="beam elements at the coarsest level")
    pr.add_argument(
        "--mesh-size", type=float, default=2.5, help="shell element size at the coarsest level [m]"
    )
    pr.add_argument(
        "--symmetry",
        default=None,
        choices=("auto", "half", "full"),
        help="shell: the half model (symmetric modes) where the carbody is symmetric, always, or never "
        "(default: the file's [carbody.modes] symmetry, else auto)",
    )

    pd = command("design", "absorber designs for an equipment's mounts", _cmd_design, "out/design")
    pd.epilog = (
        "closed-form, hinf and vehicle design one unit for one speed; band designs every unit "
        "with [equipment.bounds] together over --speeds, under the units' [equipment.limits]. " + OUT_POLICY
    )
    pd.add_argument("vehicle", help="vehicle file or case name")
    pd.add_argument(
        "--method",
        default="closed-form",
        choices=("closed-form", "hinf", "vehicle", "band"),
        help="design method",
    )
    single = pd.add_argument_group("one unit (closed-form, hinf, vehicle)")
    single.add_argument("--equipment", default=None, help="equipment name (default: the first)")
    single.add_argument(
        "--speed", type=float, default=None, help="speed [km/h] of the time-lagged input (default: in phase)"
    )
    single.add_argument("--refined", action="store_true", help="free-free refinement (mu', reduced mass)")
    band = pd.add_argument_group("every unit over a speed band (band)")
    band.add_argument(
        "--speeds", default=None, help="km/h: start:stop:step or a comma list (default 200:350:25)"
    )
    band.add_argument("--track", default=None, choices=TRACKS, help="track spectrum (default german-low)")
    band.add_argument(
        "--objective", default=None, choices=tuple(OBJECTIVES), help="ride objective (default sperling)"
    )
    band.add_argument(
        "--seed", type=int, default=None, help="seed of the global search and the time check (default 1)"
    )
    band.add_argument(
        "--robust", action="store_true", help="minimise the worst case over the service scenarios"
    )
    band.add_argument(
        "--global-iterations",
        type=int,
        default=None,
        help="generations of the global search (default 30; 0: local only)",
    )
    band.add_argument(
        "--pareto-points", type=int, default=None, help="points of the trade-off (default 7; 0: none)"
    )
    band.add_argument(
        "--pareto-measure",
        default=None,
        choices=("acceleration", "stroke"),
        help="equipment motion of the trade-off (default acceleration)",
    )
    band.add_argument(
        "--duration", type=float, default=None, help="record length [s] of the time-domain check (default 60)"
    )
    band.add_argument("--quiet", action="store_true", help="no progress bar")
    pd.add_argument(
        "--write-vehicle",
        default=None,
        metavar="FILE",
        help="write the vehicle file with the designed mounts (never the input file)",
    )
    pd.add_argument("--force", action="store_true", help="let --write-vehicle replace an existing file")
    single.add_argument(
        "--write-scheme",
        default=None,
        choices=KINDS,
        help="which design --write-vehicle writes (default three_element)",
    )
    carbody_options(pd)

    pr2 = command("ride", "RMS and Sperling over a speed range for each mount scheme", _cmd_ride, "out/ride")
    pr2.add_argument("vehicle", help="vehicle file or case name")
    pr2.add_argument("--speeds", default="160:360:20", help="km/h: start:stop:step or a comma list")
    pr2.add_argument("--track", default="fra5", choices=TRACKS, help="track spectrum")
    pr2.add_argument("--duration", type=float, default=60.0, help="record length [s]")
    pr2.add_argument("--seed", type=int, default=1, help="random seed of the track profile")
    pr2.add_argument(
        "--profile", default=None, help="measured profile CSV (distance_m, elevation_m) instead of --track"
    )
    pr2.add_argument("--no-designs", action="store_true", help="only the schemes of the vehicle file")
    pr2.add_argument("--quiet", action="store_true", help="no progress bar")
    carbody_options(pr2)

    ps = command("sweep", "run a parameter study (study file or shipped study name)", _cmd_sweep)
    ps.epilog = (
        "The study resumes in --out: finished cases are kept in cases.jsonl under an id of the whole "
        "resolved case (vehicle, settings, outputs, code version), so an edited study computes what "
        "changed; results.csv and the plots are rewritten atomically."
    )
    ps.add_argument("study", help="study TOML or a shipped study (ride_speed_seed, mesh_refinement)")
    ps.add_argument(
        "--executor", default="local", choices=("serial", "local", "dask"), help="where cases run"
    )
    ps.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    ps.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    ps.add_argument(
        "--format", default="csv", choices=("csv", "parquet"), help="results table (parquet needs pyarrow)"
    )
    ps.add_argument("--retry-failed", action="store_true", help="run again the cases that failed")
    ps.add_argument("--quiet", action="store_true", help="no progress bar")
    ps.add_argument("--out", default=None, help="output folder (default out/sweep/<study name>)")
    carbody_options(ps)

    pm = command("modes", "carbody modes: table, NPZ, VTU and UFF files", _cmd_modes, "out/modes")
    pm.add_argument("vehicle", help="vehicle file or case name")
    pm.epilog = (
        "Every setting not given is the vehicle file's [carbody.modes] (source, n_modes or "
        "max_frequency_hz, n_elements, mesh_size_m, symmetry). " + OUT_POLICY
    )
    pm.add_argument(
        "--model", default=None, choices=MODELS, help="carbody model (default: the file's source)"
    )
    pm.add_argument("--n-modes", type=int, default=None, help="vertical modes to keep (default: the file's)")
    pm.add_argument(
        "--elements", type=int, default=None, help="beam elements, eb and timoshenko (default: the file's)"
    )
    pm.add_argument(
        "--mesh-size", type=float, default=None, help="shell element size [m] (default: the file's)"
    )
    pm.add_argument(
        "--symmetry",
        default=None,
        choices=("auto", "half", "full"),
        help="shell: half model, full model, or the half where symmetric (default: the file's)",
    )
    pm.add_argument(
        "--mesh", default=None, help="shell from a quadrilateral mesh file (e.g. Gmsh .msh) via meshio"
    )
    pm.add_argument("--quiet", action="store_true", help="no progress bar")

    pc = command("compare", "Euler–Bernoulli vs Timoshenko vs shell carbody", _cmd_compare, "out/compare")
    pc.add_argument("vehicle", help="vehicle file or case name (with a [carbody.section] table)")
    pc.add_argument(
        "--mesh-size",
        type=float,
        default=None,
        help="shell element size [m] (default: the file's, else 0.625)",
    )
    pc.add_argument("--elements", type=int, default=None, help="beam elements (default: the file's, else 32)")
    pc.add_argument("--quiet", action="store_true", help="no progress bar")

    pl = command(
        "calibrate",
        "fit parameters of a vehicle file to target frequencies or a measured FRF",
        _cmd_calibrate,
        "out/calibrate",
    )
    pl.add_argument("file", help="calibration TOML (or a shipped one: paper_set_a, paper_set_b)")
    pl.add_argument("--quiet", action="store_true", help="no progress bar")

    pk = command("check", "validate a vehicle or study file and list its resolved values", _cmd_check)
    pk.add_argument("file", help="vehicle or study TOML (or a shipped name)")
    return p


#: Errors of the user's input: one message, exit code 2.
USER_ERRORS = (
    ValueError,
    KeyError,
    FileNotFoundError,
    IsADirectoryError,
    NotADirectoryError,
    PermissionError,
)


def main(argv=None) -> int:
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse has printed its usage message (code 2) or the help (0)
        return int(exc.code or 0)
    import warnings

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"carbody {args.command}: warning: {message}", file=sys.stderr)

    warnings.showwarning = show
    import signal

    def stop(signum, frame):  # a termination runs the same clean-up as Ctrl-C
        raise KeyboardInterrupt

    if threading_main():
        signal.signal(signal.SIGTERM, stop)
    try:
        code = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not at interpreter exit
        return code
    except USER_ERRORS as exc:
        if args.debug:
            raise
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"carbody {args.command}: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"carbody {args.command}: interrupted; earlier outputs were left as they were", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of the output went away (e.g. `| head`): stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as exc:  # a failure of the run itself, not of the input
        if args.debug:
            raise
        print(
            f"carbody {args.command}: failed: {type(exc).__name__}: {exc} (run with --debug for the traceback)",
            file=sys.stderr,
        )
        return 1


def threading_main() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


if __name__ == "__main__":
    sys.exit(main())
