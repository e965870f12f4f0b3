"""``carbody refine``: mesh refinement of a carbody model against exact or extrapolated frequencies."""

from __future__ import annotations

from carbody.commands.common import add_command, file_note


def add_parser(subparsers) -> None:
    """The ``refine`` sub-command and its options."""
    p = add_command(subparsers, "refine", "mesh refinement study of the carbody model", run, "out/refine")
    p.add_argument("vehicle", nargs="?", default="paper_set_a", help="vehicle file or case name")
    p.add_argument("--model", default="eb", choices=("eb", "timoshenko", "shell"), help="carbody model")
    p.add_argument("--levels", type=int, default=4, help="number of refinement levels")
    p.add_argument("--start", type=int, default=8, help="beam elements at the coarsest level")
    p.add_argument(
        "--mesh-size", type=float, default=2.5, help="shell element size at the coarsest level [m]"
    )
    p.add_argument(
        "--symmetry",
        default=None,
        choices=("auto", "half", "full"),
        help="shell: the half model (symmetric modes) where the carbody is symmetric, always, or never "
        "(default: the file's [carbody.modes] symmetry, else auto)",
    )


def run(args) -> int:
    """Run the refinement into ``args.out``; the exit code."""
    from carbody.analyses.refine import refine
    from carbody.reports.output import OutputFolder

    file_note(args.vehicle, "refine")
    with OutputFolder(args.out) as tmp:
        result = refine(args.vehicle, args.model, args.levels, args.start, args.mesh_size, tmp, args.symmetry)
    for line in result.table:
        print(line)
    print(result.summary)
    print(f"wrote {args.out}/refine.csv, refine.png, refine.json")
    return 0
