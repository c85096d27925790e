"""`profiles optimise`: the travel-time / comfort Pareto front of optimal lead profiles.

Thin layer: arguments are parsed and checked by argparse types (`profiles.cliutil.ranged`,
`integer`), so each bad value is one line naming its flag; the front is computed by
`profiles.optimal`, compared with the paper's profiles by `profiles.front` and drawn by
`profiles.plotting.pareto_figure`; this module formats the table, JSON (`profiles.output`) and
files. Registered on the `profiles` command by `add_parser(subparsers)`.

Usage::

    profiles optimise --distance 720 --vmax 15.4                 # front of integral j^2, 20 points
    profiles optimise --objective vdv --jmax 2 --points 10 --json
    profiles optimise --time 60.184 --amax 1.72 --dmax 1.72      # one profile, 60.184 s
    profiles optimise --out front/                               # + CSVs and the Pareto plot

Defaults: the paper's 720 m at 15.4 m/s, acceleration and deceleration limits of 2.5 m/s^2 (the
paper's "comfortable acceleration range is between +-2.5 m/s^2") and no jerk limit.

Exit status: 0 done; 2 bad input (one line on stderr naming the flag; a ``--time`` below the
minimum gives "--time: infeasible: the minimum travel time under these limits is X s", and a
``--time`` so close above the jerk-unlimited minimum that only infinite jerk attains it gives the
least time a finite-jerk profile needs); 1 the solver failed or its answer failed verification
(the status and the travel time named), 130 interrupted. Budgets, checked before any solve: --intervals <= 5000, --points <= 500,
--max-iter <= 100000; each number in its physical range (`profiles.ranges`). No output folder is written unless everything succeeded.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import sys
from pathlib import Path
from typing import Any

from typing import TYPE_CHECKING

from . import defaults
from .cliutil import Reporter, add_verbosity, budget, ranged
from .errors import InfeasibleProfileError, ProfileError
from .limits import COMFORT_ACCEL, OBJECTIVES, ProfileLimits
if TYPE_CHECKING:  # numpy loads with them: when the command runs, not for --help
    from .front import Front, FrontPoint

PROG = "profiles optimise"

#: Cell format of each measure in the table.
_SPEC = {"travel_time_s": ".3f", "peak_accel_mps2": ".4f", "peak_decel_mps2": ".4f", "peak_jerk_mps3": ".4f",
         "jerk_sq_integral_m2ps5": ".5f", "vdv_mps175": ".5f"}


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``optimise`` subcommand on an argparse subparsers object; returns its parser."""
    p = subparsers.add_parser(
        "optimise", help="Pareto front of optimal profiles: travel time against jerk or VDV (convex programs declared in CasADi)",
        description="Optimal rest-to-rest lead profiles (declared in CasADi; integral j^2 a QP for DAQP, peak jerk an "
                    "LP for HiGHS, VDV by an interior point with IPOPT as its fallback; every answer verified) and the Pareto front of travel time "
                    "against a comfort objective, beside the step, ramp and smooth profiles.")
    p.add_argument("--distance", type=ranged("distance"), default=defaults.PAPER_DISTANCE,
                   help="distance between the stops [m] (default 720)")
    p.add_argument("--vmax", type=ranged("vmax"), default=defaults.PAPER_VMAX, help="speed limit [m/s] (default 15.4)")
    p.add_argument("--amax", type=ranged("max_accel"), default=COMFORT_ACCEL,
                   help="acceleration limit [m/s^2] (default 2.5, the paper's comfortable range)")
    p.add_argument("--dmax", type=ranged("max_decel"), default=COMFORT_ACCEL,
                   help="deceleration limit, positive [m/s^2] (default 2.5)")
    p.add_argument("--jmax", type=ranged("max_jerk", none="none"), default=None,
                   help="jerk limit [m/s^3], or none (default none)")
    p.add_argument("--objective", choices=OBJECTIVES, default="jerk",
                   help="jerk (integral j^2 dt), peak-jerk, vdv or time (default jerk)")
    p.add_argument("--points", type=budget("points"), default=defaults.FRONT_POINTS,
                   help=f"points of the front (default {defaults.FRONT_POINTS})")
    p.add_argument("--slack", type=ranged("slack"), default=1.5,
                   help="front ends at SLACK x the minimum travel time, > 1 (default 1.5)")
    p.add_argument("--time", type=ranged("travel_time"), default=None, help="one profile with this travel time [s] instead of a front")
    p.add_argument("--intervals", type=budget("n_intervals"), default=200, help="intervals of the transcription (default 200)")
    p.add_argument("--max-iter", type=budget("max_iter"), default=3000, help="solver iteration cap per solve (DAQP, simplex or IPOPT-fallback iterations; the VDV interior point has its own cap of 100; default 3000)")
    p.add_argument("--out", default=None, metavar="DIR", help="write front.csv, references.csv, one CSV per profile "
                                                              "and pareto.png into DIR (atomically)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    add_verbosity(p)
    p.set_defaults(func=run)
    return p


# ------------------------------------------------------------------------------------------- compute
def _front(args: argparse.Namespace, limits: ProfileLimits) -> Front:
    """The front the command asks for (one point with --time)."""
    from . import optimal  # casadi is imported only when the command runs
    from .front import Front, FrontPoint

    if args.time is None:
        return optimal.optimise(args.distance, limits, args.objective, args.points, slack=args.slack,
                                n_intervals=args.intervals, max_iter=args.max_iter)
    try:
        prof = optimal.solve_profile(args.distance, limits, args.objective, args.time,
                                     n_intervals=args.intervals, max_iter=args.max_iter)
    except InfeasibleProfileError as exc:  # the one error that depends on --time and the limits together
        raise InfeasibleProfileError(f"--time: {exc}") from None
    return Front((FrontPoint.from_profile(prof, "opt-01"),), args.objective, args.distance, limits,
                 optimal.minimum_time(args.distance, limits), 0, {"travel_time_request_s": args.time})


# ------------------------------------------------------------------------------------------- output
def _grid(heads: list[str], rows: list[list[str]], left: set[int]) -> list[str]:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(heads)]
    return [("  " + "  ".join(c.ljust(w) if i in left else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths)))).rstrip()
            for r in [heads, *rows]]


def _table(front: Front, refs: list[tuple[FrontPoint, str, str | None]], single: bool) -> str:
    from .front import MEASURES, OBJECTIVE_LABEL
    from .output import format_value

    lim = front.limits
    jl = "no jerk limit" if lim.max_jerk is None else f"jerk <= {lim.max_jerk:g} m/s^3"
    if front.objective == "time":
        what = "minimum-time profile"
    elif single:
        what = "optimal profile"
    else:
        what = f"Pareto front: {OBJECTIVE_LABEL[front.objective].split(' [')[0]} against travel time"
    lines = [f"{what} ({front.objective}), {front.distance_m:g} m under {lim.max_speed:g} m/s, "
             f"accel <= {lim.max_accel:g} m/s^2, decel <= {lim.max_decel:g} m/s^2, {jl}"]
    how = "closed form: no jerk limit" if lim.max_jerk is None else "closed form"
    lines.append(f"minimum travel time under these limits: {front.minimum_time_s:.4f} s ({how})")
    if not single and front.objective != "time":
        lines.append(f"{len(front.points)} non-dominated points up to {front.meta.get('slack', 0):g} x the minimum "
                     f"({front.dominated} dominated dropped)")
    cells = lambda p: [format_value(v, spec=_SPEC[k]) for k, v in p.measures().items()]  # noqa: E731
    heads = [h for _, h in MEASURES]
    lines += _grid(["point", *heads, "status", "iterations", "solve time [s]"],
                   [[p.label, *cells(p), p.status, str(p.iterations), f"{p.solve_time_s:.3f}"] for p in front.points], {0})
    lines.append("the paper's profiles (profiles.step/ramp/cubic at their defaults) against it:")
    lines += _grid(["profile", *heads, "against the front"], [[r.label, *cells(r), text] for r, text, _ in refs],
                   {0, len(heads) + 1})
    return "\n".join(lines)


def _json(front: Front, refs: list[tuple[FrontPoint, str, str | None]]) -> str:
    from .output import to_json, unbounded_keys

    doc = front.to_dict()
    for p in doc["front"]:
        p["unbounded"] = unbounded_keys(p)
    doc["references"] = []
    for r, text, by in refs:
        m = {"label": r.label, **r.measures()}
        doc["references"].append({**m, "standing": text, "dominated_by": by, "unbounded": unbounded_keys(m)})
    return to_json(doc)


def _csv_text(rows: list[dict[str, Any]]) -> str:
    """CSV with the keys of the first row as header; finite floats at full precision (repr),
    everything else as `profiles.output.format_value` writes it (inf, nan)."""
    from .output import format_value

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(rows[0]))
    for r in rows:
        w.writerow([repr(v) if isinstance(v, float) and math.isfinite(v) else format_value(v) for v in r.values()])
    return buf.getvalue()


def _write_folder(out: Path, front: Front, refs: list[tuple[FrontPoint, str, str | None]]) -> None:
    """Write the results into a temporary folder beside `out`, then rename it into place."""
    from .fileio import atomic_dir
    from .plotting import pareto_figure, save_figure

    with atomic_dir(out) as tmp:
        rows = []
        for p in front.points:
            p.profile.to_csv(tmp / f"{p.label}.csv")
            # Solve times are left out of the files: same input, same bytes.
            rows.append({**p.to_dict(timing=False), "profile_csv": f"{p.label}.csv"})
        (tmp / "front.csv").write_text(_csv_text(rows))
        (tmp / "references.csv").write_text(_csv_text([{"label": r.label, **r.measures(), "dominated_by": by or ""}
                                                       for r, _, by in refs]))
        save_figure(pareto_figure(front, [r for r, _, _ in refs]), tmp / "pareto.png")


#: Library parameter -> the flag that sets it, so that a library message names the flag.
_FLAGS = {"n_intervals": "--intervals", "max_iter": "--max-iter", "travel_time": "--time", "points": "--points",
          "slack": "--slack", "distance": "--distance", "max_speed": "--vmax", "max_accel": "--amax",
          "max_decel": "--dmax", "max_jerk": "--jmax"}


def _as_flags(message: str) -> str:
    """`message` with a leading library parameter name replaced by its flag."""
    head, sep, rest = message.partition(":")
    return f"{_FLAGS[head]}{sep}{rest}" if head in _FLAGS else message


# ------------------------------------------------------------------------------------------- command
def run(args: argparse.Namespace) -> int:
    """Run ``profiles optimise``; returns the exit status (0, 1 solver failure, 2 bad input)."""
    from .front import references, standing
    from .ocp import OptimisationError

    say = Reporter.from_args(PROG, args)

    try:
        if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():
            raise ProfileError(f"--out: {args.out} exists and is not a folder")
        limits = ProfileLimits(args.vmax, args.amax, args.dmax, args.jmax)  # valid: argparse checked each flag
        ref_points = references(args.distance, args.vmax)  # cheap, and it checks their grids before any solve
        say.progress(f"{args.objective} optimum at {args.time:g} s" if args.time is not None else
                     f"{args.objective} front of {args.points} points on {args.intervals} intervals")
        front = _front(args, limits)
        say.detail(f"{len(front.points)} points; solver time {sum(p.solve_time_s for p in front.points):.3f} s, "
                   f"{sum(p.iterations for p in front.points)} iterations")
        refs = [(r, *standing(r, front)) for r in ref_points]
        if args.out is not None:
            _write_folder(Path(args.out), front, refs)
    except ProfileError as exc:
        sys.stderr.write(f"{PROG}: error: {_as_flags(str(exc))}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"{PROG}: interrupted; nothing written\n")
        return 130
    except OSError as exc:
        if isinstance(exc, BrokenPipeError):  # the reader left (`... | head`): not an error
            raise
        sys.stderr.write(f"{PROG}: error: --out: cannot write {exc.filename or args.out}: {exc.strerror or exc}\n")
        return 2
    except OptimisationError as exc:
        sys.stderr.write(f"{PROG}: error: the solver failed (status {exc.status}): {exc}\n")
        return 1
    if args.json:
        print(_json(front, refs))
    else:
        print(_table(front, refs, args.time is not None))
    if args.out is not None:  # on stderr: stdout holds the table or the JSON
        say.note(f"wrote {args.out}: front.csv, references.csv, pareto.png and {len(front.points)} profile CSVs")
    return 0


__all__ = ["add_parser", "run"]
