"""``carbody paper``: the seed paper's figures and tables on a vehicle case."""

from __future__ import annotations

import time

from carbody.commands.common import add_carbody_options, add_command, add_quiet, file_note, print_file_report


def add_parser(subparsers) -> None:
    """The ``paper`` sub-command and its options."""
    p = add_command(subparsers, "paper", "reproduce the seed paper's figures and tables", run, "out/paper")
    p.add_argument("--case", default="paper_set_a", help="vehicle file or shipped case name")
    add_quiet(p)
    add_carbody_options(p)


def run(args) -> int:
    """Reproduce the paper into ``args.out``; the exit code."""
    from carbody.analyses.paper import reproduce
    from carbody.reports.output import OutputFolder

    file_note(args.case, "paper")
    t0 = time.perf_counter()
    with OutputFolder(args.out) as tmp:
        summary = reproduce(
            tmp,
            case=args.case,
            progress=not args.quiet,
            carbody_model=args.carbody_model,
            modes_file=args.modes,
        )
    print_file_report(summary.carbody_model.get("file"))
    f2 = summary.fig2
    shown = ", ".join(f"{k} {'not shown' if v is None else f'{v:.3f}'}" for k, v in f2.items())
    print(f"case {summary.case}: Fig. 2 peaks {shown}")
    for note in summary.fig2_notes.get(summary.case, []):
        print(f"case {summary.case}: {note}")
    print(f"wrote {args.out}/report.md and figures in {time.perf_counter() - t0:.1f} s")
    return 0
