"""``carbody compare``: Euler–Bernoulli, Timoshenko and shell carbody with the case's equipment."""

from __future__ import annotations

from carbody.commands.common import add_command, add_quiet, file_note


def add_parser(subparsers) -> None:
    """The ``compare`` sub-command and its options."""
    p = add_command(
        subparsers, "compare", "Euler–Bernoulli vs Timoshenko vs shell carbody", run, "out/compare"
    )
    p.add_argument("vehicle", help="vehicle file or case name (with a [carbody.section] table)")
    p.add_argument(
        "--mesh-size",
        type=float,
        default=None,
        help="shell element size [m] (default: the file's, else 0.625)",
    )
    p.add_argument("--elements", type=int, default=None, help="beam elements (default: the file's, else 32)")
    add_quiet(p)


def _print_models(result) -> None:
    for name, m in result.models.items():
        if m.get("refused"):
            print(f"{name:<16} refused: {m['refused']}")
            continue
        f, p = m["vert_bend_1_hz"], m["frf_at_speed"]
        print(
            f"{name:<16} VERT-BEND-1 {f:8.4f} Hz  mu_e {m['mu_e']:.4f}  {m['dofs']:>7} DOFs  {m['seconds']:.2f} s  "
            f"carbody-centre peak {p['original']['carbody_centre']['peak']:.1f} -> "
            f"{p['three_element']['carbody_centre']['peak']:.1f} (m/s²)/m with its three-element design"
        )


def run(args) -> int:
    """Compare the three models into ``args.out``; the exit code."""
    from carbody.analyses.compare import compare
    from carbody.reports.output import OutputFolder

    file_note(args.vehicle, "compare")
    with OutputFolder(args.out) as tmp:
        result = compare(
            args.vehicle, tmp, mesh_size=args.mesh_size, n_elements=args.elements, progress=not args.quiet
        )
    _print_models(result)
    for note in result.models.get("shell", {}).get("discretisation_notes", []):
        print(f"shell: {note}")
    o = result.openings
    if o and o.get("change_vs_closed_converged") is not None:
        print(
            f"openings: VERT-BEND-1 {o['change_vs_closed']:+.1%} against the closed shell at this mesh, "
            f"{o['change_vs_closed_converged']:+.1%} from the estimated converged frequencies"
        )
    refused = [n for n, m in result.models.items() if m.get("refused")]
    if refused:
        print(f"refused: {', '.join(refused)}; the other models ran")
    print(f"wrote {args.out}/compare.json, compare.md, compare_frf.png, compare_mac.png")
    return 0
