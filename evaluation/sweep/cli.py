"""The ``evaluation sweep`` subcommand: its arguments and actions (`evaluation.cli` wires it in).

``evaluation sweep SPEC [--out DIR] [--set key=value ...] [--scheduler ADDRESS|local|synchronous]
[--workers N] [--max-cases N] [--yes] [--csv] [--plot] [--dry-run] [--quiet|--verbose]`` runs a sweep;
``evaluation sweep plot results.parquet [--out DIR] [--measure KEY]`` draws a finished one.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from profiles.cliutil import Reporter, add_verbosity, bounded_integer

PROG = "evaluation sweep"


def add_parser(sub: Any) -> None:
    """Add the ``sweep`` subcommand to the `evaluation` parser's subparsers."""
    s = sub.add_parser("sweep", help="design-space sweep of a base scenario over axes of scenario keys "
                                     "(Dask: local cores or a cluster); 'sweep plot FILE' draws one")
    s.add_argument("spec", metavar="SPEC.yaml|plot", help="sweep file or packaged sweep name; or 'plot'")
    s.add_argument("results", nargs="?", metavar="RESULTS.parquet", help="with 'plot': the results file")
    s.add_argument("--out", metavar="DIR", help="sweep folder (parts, results.parquet; a rerun resumes); "
                                                "with 'plot': where the figures go (default beside the results)")
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="override a key of the base scenario (repeatable)")
    s.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="'local' (default: a LocalCluster, one worker per core), 'synchronous' (in this "
                        "process), or a scheduler address (default $DASK_SCHEDULER_ADDRESS if set)")
    s.add_argument("--workers", type=bounded_integer(1, 1024, "worker processes of the local cluster"), default=None,
                   help="worker processes of the local cluster (default: one per core)")
    s.add_argument("--max-cases", type=bounded_integer(1, 10**9, "cases"), default=10**6,
                   help="refuse sweeps of more cases unless --yes (default 1000000)")
    s.add_argument("--yes", action="store_true", help="run even more cases than --max-cases")
    s.add_argument("--limits", metavar="FILE", help="scoring limits file")
    s.add_argument("--csv", action="store_true", help="also write results.csv")
    s.add_argument("--plot", action="store_true", help="draw the heat maps (and the gain plane) into --out")
    s.add_argument("--measure", default=None, help="measure the plots colour by (default worst_driveability_score)")
    s.add_argument("--dry-run", action="store_true", help="generate the cases and their ids only; print the count")
    add_verbosity(s)
    s.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    """Run (or plot) a sweep from parsed arguments; returns the exit status."""
    from .spec import SweepError

    if args.spec == "plot":
        return _plot(args)
    if args.results is not None:
        raise SweepError(f"{args.results}: unexpected argument (only 'sweep plot' takes a results file)")
    if args.plot and not args.out:
        raise SweepError("--plot: needs --out DIR (the figures are written there)")
    from ..scoring import load_limits
    from .engine import run

    limits = load_limits(args.limits)
    reporter = Reporter.from_args(PROG, args)
    say = reporter.progress if reporter.show_progress else None
    if args.dry_run:  # every case and its id generated, none kept (driver memory O(1))
        from .engine import count_ids
        from .spec import load_spec

        spec = load_spec(args.spec, args.overrides)
        if spec.n_cases() > args.max_cases and not args.yes:
            raise SweepError(f"{spec.source}: {spec.n_cases():,} cases, more than --max-cases {args.max_cases:,}; "
                             "pass --yes to generate them")
        n, digest = count_ids(spec, limits=limits)
        print(f"{n:,} cases (ids digest {digest})")
        return 0
    try:
        df = run(args.spec, args.out, overrides=args.overrides, scheduler=args.scheduler, workers=args.workers,
                 limits=limits, max_cases=args.max_cases, yes=args.yes, csv=args.csv, progress=say,
                 note=reporter.note)
    except KeyboardInterrupt:
        where = f"; the finished chunks are in {args.out}/parts, rerun the same command to resume" if args.out else ""
        print(f"{PROG}: interrupted{where}", file=sys.stderr)
        return 130
    if args.out and args.plot:
        from .plot import plot_results

        for path in plot_results(df, args.out, spec=args.spec, overrides=args.overrides, measure=args.measure):
            reporter.note(f"wrote {path}")
    _print_summary(df, args)
    return 0


def _print_summary(df: Any, args: argparse.Namespace) -> None:
    n_err = int(df["error"].notna().sum()) if "error" in df else 0
    where = f"; wrote {args.out}/results.parquet" if args.out else ""
    best = ""
    if len(df) and df["worst_driveability_score"].notna().any():
        row = df.loc[df["worst_driveability_score"].astype("float64").idxmax()]
        best = f"; best worst-vehicle driveability {row['worst_driveability_score']:.3f} (case {row['case_id']})"
    print(f"{len(df):,} cases, {n_err} failed{best}{where}")


def _plot(args: argparse.Namespace) -> int:
    from .spec import SweepError

    if args.results is None:
        raise SweepError("plot: give the results file, e.g. evaluation sweep plot out/results.parquet")
    path = Path(args.results)
    if not path.is_file():
        raise SweepError(f"{path}: no such results file")
    import pandas as pd

    from .plot import plot_results

    try:
        df = pd.read_parquet(path)
    except Exception as exc:  # noqa: BLE001 -- any unreadable file is a user error here
        raise SweepError(f"{path}: not a sweep results file ({type(exc).__name__})") from None
    out = Path(args.out) if args.out else path.parent
    for p in plot_results(df, out, measure=args.measure):
        print(p)
    return 0


__all__ = ["add_parser", "main"]
