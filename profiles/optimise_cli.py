"""`profiles optimise`: the travel-time / comfort Pareto front of optimal lead profiles.

Thin layer over `profiles.optimal` (argument parsing, printing, files). Registered on the
`profiles` command by `add_parser(subparsers)`.

Usage::

    profiles optimise --distance 720 --vmax 15.4                 # front of integral j^2, 20 points
    profiles optimise --objective vdv --jmax 2 --points 10 --json
    profiles optimise --time 60.184 --amax 1.72 --dmax 1.72      # one profile, 60.184 s
    profiles optimise --out front/                               # + CSVs and the Pareto plot

Defaults: the paper's 720 m at 15.4 m/s, acceleration and deceleration limits of 2.5 m/s^2 (the
paper's "comfortable acceleration range is between +-2.5 m/s^2") and no jerk limit.

Exit status: 0 done; 2 bad input (one line on stderr naming the flag; a ``--time`` below the
minimum gives "infeasible: the minimum travel time under these limits is X s"); 1 the solver
failed (IPOPT's status named). No output folder is written unless everything succeeded.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
from pathlib import Path
from typing import Any

from . import analytic
from .cliutil import fmt
from .errors import ProfileError
from .limits import COMFORT_ACCEL, ProfileLimits

PROG = "profiles optimise"

_MEASURE_LABEL = {"jerk": "integral j^2 [m^2/s^5]", "peak-jerk": "peak jerk [m/s^3]", "vdv": "VDV [m/s^1.75]",
                  "time": "travel time [s]"}
_COLUMNS = (("travel_time_s", "travel time [s]", ".3f"), ("peak_accel_mps2", "peak accel [m/s^2]", ".4f"),
            ("peak_jerk_mps3", "peak jerk [m/s^3]", ".4f"), ("jerk_sq_integral", "integral j^2 [m^2/s^5]", ".5f"),
            ("vdv", "VDV [m/s^1.75]", ".5f"))


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``optimise`` subcommand on an argparse subparsers object; returns its parser."""
    p = subparsers.add_parser(
        "optimise", help="Pareto front of optimal profiles: travel time against jerk or VDV (CasADi/IPOPT)",
        description="Optimal rest-to-rest lead profiles (CasADi + IPOPT) and the Pareto front of travel time "
                    "against a comfort objective, beside the step, ramp and smooth profiles.")
    # Numbers are parsed by `run`, not argparse, so that each error is one line naming the flag.
    p.add_argument("--distance", default=str(analytic.PAPER_DISTANCE), help="distance between the stops [m] (default 720)")
    p.add_argument("--vmax", default=str(analytic.PAPER_VMAX), help="speed limit [m/s] (default 15.4)")
    p.add_argument("--amax", default=str(COMFORT_ACCEL), help="acceleration limit [m/s^2] (default 2.5, the paper's comfortable range)")
    p.add_argument("--dmax", default=str(COMFORT_ACCEL), help="deceleration limit, positive [m/s^2] (default 2.5)")
    p.add_argument("--jmax", default="none", help="jerk limit [m/s^3], or none (default none)")
    p.add_argument("--objective", default="jerk", help="jerk (integral j^2 dt), peak-jerk, vdv or time (default jerk)")
    p.add_argument("--points", default="20", help="points of the front (default 20)")
    p.add_argument("--slack", default="1.5", help="front ends at SLACK x the minimum travel time (default 1.5)")
    p.add_argument("--time", default=None, help="one profile with this travel time [s] instead of a front")
    p.add_argument("--intervals", default="200", help="intervals of the transcription (default 200)")
    p.add_argument("--max-iter", default="3000", help="IPOPT iteration cap per solve (default 3000)")
    p.add_argument("--out", default=None, metavar="DIR", help="write front.csv, references.csv, one CSV per profile "
                                                              "and pareto.png into DIR (atomically)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.set_defaults(func=run)
    return p


# ------------------------------------------------------------------------------------------- parsing
def _number(flag: str, text: str, unit: str, *, lower: float = 0.0, strict: bool = True) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    ok = math.isfinite(value) and (value > lower if strict else value >= lower)
    if not ok:
        rel = ">" if strict else ">="
        raise ProfileError(f"{flag}: must be a finite number {rel} {lower:g}{unit}, got {text!r}")
    return value


def _integer(flag: str, text: str, lower: int) -> int:
    try:
        value = int(text)
    except (TypeError, ValueError):
        raise ProfileError(f"{flag}: must be an integer >= {lower}, got {text!r}") from None
    if value < lower:
        raise ProfileError(f"{flag}: must be an integer >= {lower}, got {text!r}")
    return value


def _request(args: argparse.Namespace) -> dict[str, Any]:
    """Validated inputs of the command (ProfileError naming the flag)."""
    req: dict[str, Any] = {
        "distance": _number("--distance", args.distance, " m"),
        "vmax": _number("--vmax", args.vmax, " m/s"),
        "amax": _number("--amax", args.amax, " m/s^2"),
        "dmax": _number("--dmax", args.dmax, " m/s^2"),
    }
    j = str(args.jmax).strip().lower()
    req["jmax"] = None if j in ("none", "") else _number("--jmax", args.jmax, " m/s^3 (or none)")
    from .ocp import OBJECTIVES

    if args.objective not in OBJECTIVES:
        raise ProfileError(f"--objective: must be one of {', '.join(OBJECTIVES)}, got {args.objective!r}")
    req["objective"] = args.objective
    req["points"] = _integer("--points", args.points, 1)
    req["slack"] = _number("--slack", args.slack, "", lower=1.0)
    req["time"] = None if args.time is None else _number("--time", args.time, " s")
    req["intervals"] = _integer("--intervals", args.intervals, 10)
    req["max_iter"] = _integer("--max-iter", args.max_iter, 1)
    if args.out is not None:
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise ProfileError(f"--out: {args.out} exists and is not a folder")
    return req


# ------------------------------------------------------------------------------------------- results
def _references(distance: float, vmax: float) -> list[dict[str, Any]]:
    """The paper's step, ramp and smooth profiles at their defaults (`profiles.analytic`)."""
    rows = []
    for name, make in (("step", analytic.step), ("ramp", analytic.ramp), ("smooth", analytic.cubic)):
        prof = make(distance, vmax)
        s = prof.summary()
        rows.append({"label": name, "travel_time_s": s["travel_time_s"],
                     "peak_accel_mps2": max(s["peak_accel_mps2"], s["peak_decel_mps2"]),
                     "peak_jerk_mps3": s["peak_jerk_mps3"], "jerk_sq_integral": s["jerk_sq_integral"],
                     "vdv": s["vdv"]})
    return rows


def _standing(ref: dict[str, Any], front: Any, limits: ProfileLimits) -> tuple[str, str | None]:
    """Where a reference profile stands against the front: a sentence and the dominating point."""
    key = {"jerk": "jerk_sq_integral", "peak-jerk": "peak_jerk_mps3", "vdv": "vdv", "time": "travel_time_s"}[front.objective]
    T, m = ref["travel_time_s"], ref[key]
    over = []
    if ref["peak_accel_mps2"] > max(limits.max_accel, limits.max_decel) * (1 + 1e-6):
        over.append("acceleration")
    if limits.max_jerk is not None and ref["peak_jerk_mps3"] > limits.max_jerk * (1 + 1e-6):
        over.append("jerk")
    outside = f" (exceeds the {' and '.join(over)} limit{'s' if len(over) > 1 else ''})" if over else ""
    if T < front.minimum_time_s * (1 - 1e-9):
        return f"faster than the minimum time {front.minimum_time_s:.3f} s under the limits{outside}", None
    if front.objective == "time":
        return f"{T - front.minimum_time_s:.3f} s slower than the minimum time{outside}", None
    earlier = [p for p in front.points if p.travel_time_s <= T * (1 + 1e-9)]
    best = min(earlier, key=lambda p: getattr(p, key), default=None)
    if best is not None and getattr(best, key) < m:
        if math.isinf(m):
            gain = f"finite {_MEASURE_LABEL[front.objective].split(' [')[0]} instead of inf"
        else:
            gain = f"{100 * (1 - getattr(best, key) / m):.1f} % less {_MEASURE_LABEL[front.objective].split(' [')[0]}"
        sooner = "same travel time" if T - best.travel_time_s < 5e-4 else f"{T - best.travel_time_s:.3f} s sooner"
        return f"dominated by {best.label}: {sooner}, {gain}{outside}", best.label
    return f"not dominated by the front{outside}", None


def _json_value(v: Any) -> Any:
    return None if isinstance(v, float) and not math.isfinite(v) else v


def _table(front: Any, refs: list[dict[str, Any]], limits: ProfileLimits, single: bool) -> str:
    lines = []
    jl = "no jerk limit" if limits.max_jerk is None else f"jerk <= {limits.max_jerk:g} m/s^3"
    if front.objective == "time":
        what = "minimum-time profile"
    elif single:
        what = "optimal profile"
    else:
        what = f"Pareto front: {_MEASURE_LABEL[front.objective].split(' [')[0]} against travel time"
    lines.append(f"{what} ({front.objective}), {front.distance_m:g} m under {limits.max_speed:g} m/s, "
                 f"accel <= {limits.max_accel:g} m/s^2, decel <= {limits.max_decel:g} m/s^2, {jl}")
    how = "closed form: no jerk limit" if limits.max_jerk is None else "IPOPT, free mesh"
    lines.append(f"minimum travel time under these limits: {front.minimum_time_s:.4f} s ({how})")
    if not single and front.objective != "time":
        lines.append(f"{len(front.points)} non-dominated points up to {front.meta.get('slack', 0):g} x the minimum "
                     f"({front.dominated} dominated dropped)")
    heads = ["point"] + [h for _, h, _ in _COLUMNS] + ["status", "iterations", "solve time [s]"]
    rows = []
    for p in front.points:
        d = p.to_dict()
        rows.append([p.label] + [fmt(getattr(p, k), f) for k, _, f in _COLUMNS]
                    + [p.status, str(p.iterations), f"{d['solve_time_s']:.3f}"])
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(heads)]
    lines.append("  " + "  ".join(h.rjust(w) if i else h.ljust(w) for i, (h, w) in enumerate(zip(heads, widths))))
    for r in rows:
        lines.append("  " + "  ".join(c.rjust(w) if i else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths))))
    lines.append("the paper's profiles (profiles.step/ramp/cubic at their defaults) against it:")
    rheads = ["profile"] + [h for _, h, _ in _COLUMNS] + ["against the front"]
    rrows = [[r["label"]] + [fmt(r[k], f) for k, _, f in _COLUMNS] + [r["standing"]] for r in refs]
    rw = [max(len(h), *(len(r[i]) for r in rrows)) for i, h in enumerate(rheads)]
    lines.append(("  " + "  ".join(h.ljust(w) if i in (0, len(rw) - 1) else h.rjust(w) for i, (h, w) in enumerate(zip(rheads, rw)))).rstrip())
    for r in rrows:
        lines.append(("  " + "  ".join(c.ljust(w) if i in (0, len(rw) - 1) else c.rjust(w) for i, (c, w) in enumerate(zip(r, rw)))).rstrip())
    return "\n".join(lines)


def _csv_text(rows: list[dict[str, Any]], fields: list[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(fields)
    for r in rows:
        w.writerow(["inf" if isinstance(r[f], float) and math.isinf(r[f]) else
                    (repr(r[f]) if isinstance(r[f], float) else r[f]) for f in fields])
    return buf.getvalue()


_FILE_FIELDS = {"travel_time_s": "travel_time_s", "peak_accel_mps2": "peak_accel_mps2", "peak_jerk_mps3": "peak_jerk_mps3",
                "jerk_sq_integral": "jerk_sq_integral_m2ps5", "vdv": "vdv_mps1_75"}


def _pareto_figure(front: Any, refs: list[dict[str, Any]]):
    from .plotting import plt

    key = {"jerk": "jerk_sq_integral", "peak-jerk": "peak_jerk_mps3", "vdv": "vdv", "time": "jerk_sq_integral"}[front.objective]
    label = _MEASURE_LABEL["jerk" if front.objective == "time" else front.objective]
    fig, ax = plt.subplots(figsize=(7.5, 5))
    xs = [p.travel_time_s for p in front.points]
    ys = [getattr(p, key) for p in front.points]
    finite = [(x, y) for x, y in zip(xs, ys) if math.isfinite(y) and y > 0]
    if finite:
        ax.plot(*zip(*finite), "o-", color="tab:blue", label=f"optimal front ({front.objective})", markersize=4)
    markers = {"step": "s", "ramp": "^", "smooth": "D"}
    for r in refs:
        y = r[key]
        if y is not None and math.isfinite(y) and y > 0:
            ax.plot([r["travel_time_s"]], [y], markers[r["label"]], color="tab:red", label=r["label"])
        else:
            ax.axvline(r["travel_time_s"], color="tab:red", linestyle=":", linewidth=1)
            ax.annotate(f"{r['label']} ({label.split(' [')[0]} = inf)", (r["travel_time_s"], 0.98),
                        xycoords=("data", "axes fraction"), rotation=90, va="top", ha="right", fontsize=8)
    ax.axvline(front.minimum_time_s, color="grey", linestyle="--", linewidth=1, label="minimum time under the limits")
    ax.set_yscale("log")
    ax.set_xlabel("travel time [s]")
    ax.set_ylabel(label)
    lim = front.limits
    jl = "no jerk limit" if lim.max_jerk is None else f"|j| <= {lim.max_jerk:g} m/s$^3$"
    ax.set_title(f"Travel time against comfort: {front.distance_m:g} m, v <= {lim.max_speed:g} m/s, "
                 f"a in [-{lim.max_decel:g}, {lim.max_accel:g}] m/s$^2$, {jl}", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _write_folder(out: Path, front: Any, refs: list[dict[str, Any]]) -> None:
    """Write the results into a temporary folder beside `out`, then rename it into place."""
    from .fileio import atomic_dir
    from .plotting import save_figure

    with atomic_dir(out) as tmp:
        fields = ["label", *(_FILE_FIELDS[k] for k, _, _ in _COLUMNS), "status", "iterations", "profile_csv"]
        rows = []
        for p in front.points:
            fname = f"{p.label}.csv"
            p.profile.to_csv(tmp / fname)
            rows.append({"label": p.label, **{_FILE_FIELDS[k]: getattr(p, k) for k, _, _ in _COLUMNS},
                         "status": p.status, "iterations": p.iterations, "profile_csv": fname})
        # Solve times are left out of the files: same input, same bytes.
        (tmp / "front.csv").write_text(_csv_text(rows, fields))
        rfields = ["label", *(_FILE_FIELDS[k] for k, _, _ in _COLUMNS), "dominated_by"]
        rrows = [{"label": r["label"], **{_FILE_FIELDS[k]: r[k] for k, _, _ in _COLUMNS},
                  "dominated_by": r["dominated_by"] or ""} for r in refs]
        (tmp / "references.csv").write_text(_csv_text(rrows, rfields))
        save_figure(_pareto_figure(front, refs), tmp / "pareto.png")


# ------------------------------------------------------------------------------------------- command
def run(args: argparse.Namespace) -> int:
    """Run ``profiles optimise``; returns the exit status (0, 1 solver failure, 2 bad input)."""
    from . import optimal  # casadi is imported only when the command runs
    from .ocp import OptimisationError

    try:
        req = _request(args)
        try:
            limits = ProfileLimits(req["vmax"], req["amax"], req["dmax"], req["jmax"])
        except ProfileError as exc:  # cannot happen after _request, but name the flag if it does
            raise ProfileError(str(exc).replace("max_speed", "--vmax").replace("max_accel", "--amax")
                               .replace("max_decel", "--dmax").replace("max_jerk", "--jmax")) from None
        if req["time"] is not None:
            prof = optimal.solve_profile(req["distance"], limits, req["objective"], req["time"],
                                         n_intervals=req["intervals"], max_iter=req["max_iter"])
            point = optimal.FrontPoint.from_profile(prof, "opt-01")
            front = optimal.Front((point,), req["objective"], req["distance"], limits,
                                  optimal.minimum_time(req["distance"], limits), 0, {"travel_time_request_s": req["time"]})
        else:
            front = optimal.optimise(req["distance"], limits, req["objective"], req["points"], slack=req["slack"],
                                     n_intervals=req["intervals"], max_iter=req["max_iter"])
        refs = _references(req["distance"], req["vmax"])
        for r in refs:
            r["standing"], r["dominated_by"] = _standing(r, front, limits)
        if args.out is not None:
            _write_folder(Path(args.out), front, refs)
    except ProfileError as exc:
        sys.stderr.write(f"{PROG}: error: {exc}\n")
        return 2
    except OptimisationError as exc:
        sys.stderr.write(f"{PROG}: error: the solver failed (IPOPT status {exc.status}): {exc}\n")
        return 1
    if args.json:
        doc = front.to_dict()
        doc["references"] = [{k: _json_value(v) for k, v in r.items()} for r in refs]
        print(json.dumps(doc, indent=2, allow_nan=False))
    else:
        print(_table(front, refs, limits, req["time"] is not None))
        if args.out is not None:
            print(f"wrote {args.out}: front.csv, references.csv, pareto.png and {len(front.points)} profile CSVs")
    return 0


__all__ = ["add_parser", "run"]
