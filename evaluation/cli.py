"""Command line of the `evaluation` package: ``compare``, ``pareto``, ``report`` (the main job) and ``sweep``.

Thin: argument parsing and printing over `evaluation.compare`, `evaluation.pareto`,
`evaluation.report` and `evaluation.sweep` (whose arguments live in `evaluation.sweep.cli`). Bad input (a missing scenario, an unknown key in a limits file, a bad
number) prints one line per problem on stderr and exits with status 2, writing nothing; a solver
failure exits with status 1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from profiles.cliutil import Reporter, add_verbosity, add_version, OneLineParser, bounded_integer, console_entry, ranged
from profiles.defaults import FRONT_POINTS

#: Most points of a front (`evaluation.pareto.MAX_POINTS`, kept equal by a test; not imported here so
#: that parsing does not load the study).
MAX_POINTS = 50
_POINTS = bounded_integer(2, MAX_POINTS, "each point is an optimisation and a convoy simulation, about a second each")
_CONVOY_POINTS = bounded_integer(0, MAX_POINTS, "each point is a QP and a convoy simulation")

def to_json(obj, **kwargs) -> str:
    from profiles.output import to_json as dumps  # numpy loads with it: not for --help

    return dumps(obj, **kwargs)

PROG = "evaluation"


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog=PROG, description="Driveability of CACC convoys: compare scenarios, the travel-time / "
                "driveability Pareto front, and the paper-reproduction report.")
    add_version(p)
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser)

    c = sub.add_parser("compare", help="driveability table of one or more scenarios (one row per scenario and vehicle)")
    c.add_argument("scenarios", nargs="+", metavar="SCENARIO.yaml", help="scenario files or packaged names (fig05 ...)")
    c.add_argument("--limits", metavar="FILE", help="scoring limits file (default: the packaged one)")
    c.add_argument("--json", action="store_true", help="print JSON instead of a Markdown table")
    c.add_argument("--out", metavar="DIR", help="write compare.csv, compare.md and figures into DIR")
    c.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="override a scenario key in every scenario, as platoon simulate --set (repeatable)")
    add_verbosity(c)
    c.set_defaults(func=_compare)

    q = sub.add_parser("pareto", help="optimised lead profiles plus step/ramp/smooth through a convoy")
    q.add_argument("--distance", type=ranged("distance"), default=720.0, help="distance between the stops [m]")
    q.add_argument("--vmax", type=ranged("vmax"), default=15.4, help="speed limit [m/s]")
    q.add_argument("--points", type=_POINTS, default=FRONT_POINTS,
                   help=f"points of the lead-only front (default {FRONT_POINTS}, as profiles optimise)")
    q.add_argument("--scenario", metavar="BASE.yaml", default=None,
                   help="scenario whose convoy and dt are used (default fig16: 5 vehicles, h 0.6 s, new gains)")
    q.add_argument("--amax", type=ranged("max_accel"), default=2.5, help="front's acceleration limit [m/s^2]")
    q.add_argument("--dmax", type=ranged("max_decel"), default=2.5, help="front's deceleration limit [m/s^2]")
    q.add_argument("--jmax", type=ranged("max_jerk", none="none"), default=argparse.SUPPRESS, metavar="JMAX|none",
                   help="front's jerk limit [m/s^3], or none (default 0.4; see evaluation.pareto); when given, "
                        "also the lead's limit for the convoy-aware profile (default 0.5)")
    q.add_argument("--objective", choices=("jerk", "peak-jerk", "vdv"), default="jerk", help="front's comfort objective")
    q.add_argument("--convoy-points", type=_CONVOY_POINTS, default=12, metavar="N",
                   help="points of the convoy-aware front: convoy-optimal leads over travel time, each verified by "
                        "a full simulation (default 12; 0 for none)")
    q.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="overrides",
                   help="override a key of the base scenario, as platoon simulate --set, e.g. "
                        "--set platoon.vehicles=10 (repeatable)")
    q.add_argument("--limits", metavar="FILE", help="scoring limits file")
    q.add_argument("--json", action="store_true", help="print JSON with a 'points' list")
    q.add_argument("--out", metavar="DIR", help="write pareto.csv, pareto.md and pareto.png into DIR")
    add_verbosity(q)
    q.set_defaults(func=_pareto)

    r = sub.add_parser("report", help="run the paper's study and write DIR/index.md and DIR/index.html")
    r.add_argument("--out", metavar="DIR", default="report", help="report folder (default ./report)")
    r.add_argument("--limits", metavar="FILE", help="scoring limits file")
    r.add_argument("--points", type=_POINTS, default=FRONT_POINTS,
                   help=f"points of the lead-only front (default {FRONT_POINTS}, as profiles optimise)")
    r.add_argument("--self-contained", action="store_true",
                   help="embed the figures in index.html, so the one file stands alone")
    r.add_argument("--json", action="store_true",
                   help="print the verdict as JSON (the folder, its files, the counts and every claim)")
    add_verbosity(r)
    r.set_defaults(func=_report)

    from .sweep.cli import add_parser as add_sweep  # light: the sweep's numerics load when it runs

    add_sweep(sub)
    return p


def _compare(args: argparse.Namespace) -> int:
    from . import compare as cmp, figures
    from .scoring import load_limits

    limits = load_limits(args.limits)
    scenarios = args.scenarios
    if args.overrides:
        import platoon

        scenarios = [platoon.load_scenario(src, args.overrides) for src in scenarios]
    say = Reporter.from_args(f"{PROG} compare", args)
    results = cmp.compare(scenarios, limits, progress=say.progress)
    rows = cmp.all_rows(results)
    if args.out:
        from profiles.fileio import atomic_dir, atomic_write_text

        with atomic_dir(args.out) as tmp:
            atomic_write_text(Path(tmp) / "compare.csv", cmp.csv_text(rows))
            atomic_write_text(Path(tmp) / "compare.md", cmp.to_markdown(rows, cmp.MARKDOWN_COLUMNS))
            for k, res in enumerate(results):
                stem = f"{k + 1:02d}_{Path(str(res.name)).stem}"
                figures.time_series(res.response, str(res.name), Path(tmp) / f"{stem}_series.png")
                figures.spider(list(res.rows), f"{res.name}: driveability scores", Path(tmp) / f"{stem}_spider.png")
    if args.json:
        doc = {"limits": limits.origin,
               "scenarios": [{"name": res.name, "summary": res.summary, "vehicles": list(res.rows)} for res in results]}
        print(to_json(doc, indent=1))
    else:
        print(cmp.to_markdown(rows, cmp.MARKDOWN_COLUMNS), end="")
    return 0


def _pareto(args: argparse.Namespace) -> int:
    from . import compare as cmp, figures
    from .pareto import CONVOY_JMAX, DEFAULT_JMAX, convoy_notes, dominating_smooth, pareto_study
    from .scoring import load_limits

    say = Reporter.from_args(f"{PROG} pareto", args)
    given = hasattr(args, "jmax")  # absent: the default 0.4 and the convoy-aware profile's own 0.5
    jmax = args.jmax if given else DEFAULT_JMAX
    limits = load_limits(args.limits)
    pts = pareto_study(args.distance, args.vmax, points=args.points, base=args.scenario, max_accel=args.amax,
                       max_decel=args.dmax, max_jerk=jmax, objective=args.objective, limits=limits,
                       convoy_max_jerk=jmax if given else None, convoy_points=args.convoy_points,
                       overrides=args.overrides, progress=say.progress)
    recs = sorted((p.as_dict() for p in pts), key=lambda r: r["travel_time_s"])
    dom = [p.label for p in dominating_smooth(pts)]
    notes = convoy_notes(pts)
    if args.json:  # the JSON carries them as "notes"; said on stderr too, where a reader of the terminal sees them
        for note in notes:
            say.note(f"note: {note}")
    cols = ["label", "travel_time_s", "last_arrival_time_s", "worst_driveability_score", "worst_peak_jerk_mps3",
            "worst_peak_jerk_mps2_per_ms", "worst_vdv_mps175", "qp_worst_peak_jerk_mps3", "lead_jerk_cap_active",
            "dominated"]
    table = cmp.to_markdown(recs, cols)
    md = table + ("\n" + "".join(f"note: {n}\n" for n in notes) if notes else "")
    if args.out:
        from profiles.fileio import atomic_dir, atomic_write_text

        with atomic_dir(args.out) as tmp:
            atomic_write_text(Path(tmp) / "pareto.csv", cmp.csv_text(recs))
            atomic_write_text(Path(tmp) / "pareto.md", md)
            figures.pareto(recs, Path(tmp) / "pareto.png")
    if args.json:
        print(to_json({"distance_m": args.distance, "vmax_mps": args.vmax, "objective": args.objective,
                       "max_accel_mps2": args.amax, "max_decel_mps2": args.dmax, "max_jerk_mps3": jmax,
                       "convoy_max_jerk_mps3": jmax if given and jmax is not None else CONVOY_JMAX,
                       "convoy_points": args.convoy_points,
                       "base": args.scenario or "fig16", "overrides": list(args.overrides), "points": recs,
                       "dominating_smooth": dom, "notes": notes}, indent=1))
    else:
        print(table, end="")
        print(f"optimised profiles dominating the smooth profile: {', '.join(dom) if dom else 'none'}")
        for note in notes:
            print(f"note: {note}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from .report import build_report
    from .scoring import load_limits

    limits = load_limits(args.limits)
    say = Reporter.from_args(f"{PROG} report", args)
    res = build_report(args.out, limits, pareto_points=args.points, progress=say.progress,
                       self_contained=args.self_contained)
    if args.json:
        print(to_json({"out": str(res.out), "files": sorted(p.name for p in Path(res.out).iterdir()),
                       "claims_hold": res.n_hold, "claims_fail": res.n_fail, "claims_na": res.n_na,
                       "claims": [c.as_dict() for c in res.claims]}, indent=1))
    else:
        print(f"{res.out}/index.html: {res.n_hold} claims hold, {res.n_fail} do not, {res.n_na} n/a")
    return 0


@console_entry
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``evaluation`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; nothing written", file=sys.stderr)
        return 130
    except OSError as exc:  # an unwritable --out or unreadable file: a user error, not a crash
        if isinstance(exc, BrokenPipeError):  # the reader left (`... | head`): not an error
            raise
        where = f" {exc.filename}" if exc.filename else ""
        print(f"{PROG} {args.command}: error: cannot write or read{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except ValueError as exc:  # every user error of the toolkit subclasses ValueError
        msg = str(exc).strip() or type(exc).__name__
        for line in msg.splitlines():
            print(f"{PROG} {args.command}: error: {line}", file=sys.stderr)
        return 2
    except RuntimeError as exc:  # e.g. profiles.ocp.OptimisationError (IPOPT failed)
        status = getattr(exc, "status", "")
        print(f"{PROG} {args.command}: solver failure{f' ({status})' if status else ''}: {exc}".splitlines()[0],
              file=sys.stderr)
        return 1


__all__ = ["main", "build_parser"]
