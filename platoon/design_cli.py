"""``platoon design``: the parameter-space D-stable region of the PD gains, and string stability.

Thin argparse layer over ``platoon.design.run_design``; ``platoon/cli.py`` registers it through
``add_parser(subparsers)``. Usage::

    platoon design --sigma 0.5 --zeta 0.866 --bandwidth 20 [--kp 0.1609 --kd 0.6575]
                   [--headway 0.6] [--feedforward filtered] [--lag 0.5] [--delay 0.1]
                   [--pade 1] [--loop kg|hkg] [--points 400] [--json] [--out DIR]

Bad input gets one line on stderr naming the flag and the allowed range, exit status 2.
``--out DIR`` writes region.png (Fig. 12 style), poles.png (Fig. 13 style), string_gain.png,
string_set.png and design.json into a temporary folder beside DIR, then renames it into place.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

import numpy as np

try:  # the simulator's default, so `platoon design` and `platoon simulate` analyse the same convoy
    from platoon.model import DEFAULT_FEEDFORWARD
except ImportError:  # pragma: no cover - model module absent
    DEFAULT_FEEDFORWARD = "filtered"

from platoon.stability import FEEDFORWARDS, LOOPS, NEW_GAINS, PAPER_DELAY, PAPER_HEADWAY, PAPER_LAG


class _UsageError(ValueError):
    pass


def _jsonable(obj):
    """Replace non-finite floats (not valid JSON) by None, recursively."""
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _check(args) -> None:
    """One clear message per flag; the first problem wins (one line on stderr)."""
    def bad(flag, rng, value):
        raise _UsageError(f"platoon design: {flag}: must be {rng}, got {value!r}")

    if not (math.isfinite(args.sigma) and args.sigma >= 0):
        bad("--sigma", ">= 0 [1/s]", args.sigma)
    if not (math.isfinite(args.zeta) and 0 < args.zeta <= 1):
        bad("--zeta", "in (0, 1] [-]", args.zeta)
    if not (math.isfinite(args.bandwidth) and args.bandwidth > args.sigma):
        bad("--bandwidth", f"> --sigma = {args.sigma:g} [rad/s]", args.bandwidth)
    for flag, v, unit in (("--kp", args.kp, "[1/s^2]"), ("--kd", args.kd, "[1/s]"),
                          ("--headway", args.headway, "[s]"), ("--lag", args.lag, "[s]"),
                          ("--delay", args.delay, "[s]")):
        if not (math.isfinite(v) and v >= 0):
            bad(flag, f">= 0 {unit}", v)
    if args.pade < 1 or args.pade > 12:
        bad("--pade", "an integer in [1, 12]", args.pade)
    if args.points < 8 or args.points > 100000:
        bad("--points", "an integer in [8, 100000]", args.points)
    if args.out is not None and os.path.exists(args.out) and not os.path.isdir(args.out):
        bad("--out", "a directory path (it is an existing file)", args.out)


def _fmt_poles(poles) -> str:
    return ", ".join(f"{p.real:.4f}" + (f"{p.imag:+.4f}j" if abs(p.imag) > 0 else "") for p in poles)


def _summary(res) -> str:
    d = res.to_dict()
    sp, reg, poly = res.region.spec, res.region, res.region.polynomial
    loop = "1 + K G" if poly.loop == "kg" else f"1 + H K G (h = {poly.headway:g} s)"
    out = [f"D-region: Re s <= -{sp.sigma:g} 1/s, damping >= {sp.zeta:g} (theta {math.degrees(sp.theta):.2f} deg), "
           f"|s| <= {sp.omega_max:g} rad/s",
           f"design loop {loop}, Pade order {poly.pade_order} (degree {poly.degree}), tau {poly.lag:g} s, "
           f"phi {poly.delay:g} s"]
    if reg.empty:
        w = d["region"]["min_feasible_omega_max_radps"]
        out.append("D-stable set: EMPTY -- no (kP, kD) puts every pole in D"
                   + (f"; smallest bandwidth bound with a non-empty set: {w:.4f} rad/s"
                      if w is not None and math.isfinite(w)
                      else "; no bandwidth bound helps (the settling and damping bounds alone cannot be met)"))
    else:
        e = reg.extent
        act = ", ".join(d["region"]["active_boundaries"])
        out.append(f"D-stable set: kP in [{e[0]:.4g}, {e[1]:.4g}] 1/s^2, kD in [{e[2]:.4g}, {e[3]:.4g}] 1/s, "
                   f"area {reg.area:.4g}; bounded by: {act}" + (" (clipped by the window)" if reg.clipped else ""))

    def gains_block(title, g):
        m = g.margins
        lines = [f"{title}: kP {g.kp:.4f} 1/s^2, kD {g.kd:.4f} 1/s -> {'inside' if g.inside else 'OUTSIDE'} D",
                 f"  poles (Pade): {_fmt_poles(g.poles)}",
                 f"  poles (exact delay, dominant): {_fmt_poles(g.exact_poles)}",
                 f"  margins: settling {m['settling_margin_1ps']:+.4f} 1/s; damping {m['min_damping']:.4f} "
                 f"({m['damping_margin']:+.4f}, {m['angle_margin_deg']:+.3f} deg); max |s| {m['max_modulus_radps']:.4f} "
                 f"rad/s ({m['bandwidth_margin_radps']:+.4f})"]
        return lines

    out += gains_block("paper gains", res.paper)
    if (res.gains.kp, res.gains.kd) != (res.paper.kp, res.paper.kd):
        out += gains_block("given gains", res.gains)
    if res.recommended is not None:
        out += gains_block("recommended", res.recommended)
        out.append(f"  criterion: {res.recommended_criterion}; score {res.recommended_score:.4g}")
    ss = res.string
    hmin = "none up to 20 s" if math.isinf(res.min_headway_s) else f"{res.min_headway_s:.4f} s"
    out.append(f"string stability (kP {res.gains.kp:g}, kD {res.gains.kd:g}, h {res.headway:g} s, feedforward "
               f"{res.feedforward}): sup|Gamma| {ss.peak_gain:.4f} at {ss.peak_freq_rad_s:.4g} rad/s -> "
               f"{'string stable' if ss.string_stable else 'NOT string stable'}; minimum string-stable headway {hmin}")
    return "\n".join(out)


def _figures(res, folder: str) -> None:
    from profiles.plotting import plt, save_figure  # plt with the Agg backend selected

    from platoon.design import plot_pole_map, plot_region, plot_string_gain, string_peak_grid
    from platoon.stability import string_transfer

    marks = {"paper": (res.paper.kp, res.paper.kd)}
    if (res.gains.kp, res.gains.kd) != (res.paper.kp, res.paper.kd):
        marks["given"] = (res.gains.kp, res.gains.kd)
    if res.recommended is not None:
        marks["recommended"] = (res.recommended.kp, res.recommended.kd)

    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    plot_region(res.region, marks, ax=ax)
    if res.region.empty and math.isfinite(res.min_bandwidth[0]):
        # Show where the set opens: the same bounds with omega_max a little above its minimum.
        from platoon.design import DSpec, d_stable_region

        sp = res.region.spec
        w_relax = math.ceil(res.min_bandwidth[0] * 1.02 * 10) / 10
        relaxed = d_stable_region(res.region.polynomial, DSpec(sp.sigma, sp.zeta, w_relax), box=res.region.box)
        for k, L in enumerate(relaxed.loops):
            ax.fill(L[:, 0], L[:, 1], facecolor="none", edgecolor="0.4", hatch="...", lw=0.5, zorder=0,
                    label=f"D-stable set if omega_max = {w_relax:g} rad/s" if k == 0 else None)
        ax.legend(fontsize=7, loc="best")
    if res.region.empty:
        w = res.min_bandwidth[0]
        ax.text(0.02, 0.02, "D-stable set empty" + (f"; needs omega_max >= {w:.4f} rad/s" if math.isfinite(w) else ""),
                transform=ax.transAxes, fontsize=8)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.1, top=0.93)
    save_figure(fig, os.path.join(folder, "region.png"))

    poles = {f"paper gains ({res.paper.kp:g}, {res.paper.kd:g})": res.paper.poles}
    if res.recommended is not None:
        poles[f"recommended ({res.recommended.kp:.4g}, {res.recommended.kd:.4g})"] = res.recommended.poles
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8))
    plot_pole_map(poles, res.region.spec, ax=axes)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.11, top=0.93, wspace=0.22)
    save_figure(fig, os.path.join(folder, "poles.png"))

    w = np.logspace(-2, 2, 800)
    curves = {}
    for ff in FEEDFORWARDS:
        g = np.abs(string_transfer(w, res.gains.kp, res.gains.kd, res.headway, ff, res.region.polynomial.lag,
                                   res.region.polynomial.delay))
        curves[f"F {ff}, h {res.headway:g} s (peak {max(g.max(), 1.0):.3f})"] = (w, g)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    plot_string_gain(curves, ax=ax)
    ax.set_title(f"|Gamma(jw)| for kP {res.gains.kp:g}, kD {res.gains.kd:g} (exact delay)", fontsize=9)
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.1, top=0.93)
    save_figure(fig, os.path.join(folder, "string_gain.png"))

    b = res.region.box
    kp, kd = np.meshgrid(np.linspace(max(b[0], 0.0), b[1], 70), np.linspace(max(b[2], 0.0), b[3], 70), indexing="ij")
    peak = string_peak_grid(kp, kd, res.headway, res.feedforward, res.region.polynomial.lag,
                            res.region.polynomial.delay)
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    plot_region(res.region, marks, ax=ax, string_set={
        "kp": kp, "kd": kd, "peak": peak,
        "label": f"string stable, h {res.headway:g} s, F {res.feedforward} (hatched)"})
    fig.subplots_adjust(left=0.11, right=0.97, bottom=0.1, top=0.93)
    save_figure(fig, os.path.join(folder, "string_set.png"))


def _write_folder(res, text: str, out: str) -> None:
    """Figures and design.json into a temporary folder beside `out`, then renamed into place."""
    from profiles.fileio import atomic_dir

    with atomic_dir(out) as tmp:
        _figures(res, str(tmp))
        (tmp / "design.json").write_text(text + "\n", encoding="utf-8")


def run(args) -> int:
    """Execute ``platoon design`` for parsed ``args``; returns the exit status."""
    from platoon.design import DSpec, run_design
    from platoon.stability import StabilityError

    try:
        _check(args)
        res = run_design(DSpec(args.sigma, args.zeta, args.bandwidth), lag=args.lag, delay=args.delay,
                         loop=args.loop, headway=args.headway, pade_order=args.pade, feedforward=args.feedforward,
                         kp=args.kp, kd=args.kd, n_points=args.points)
    except (_UsageError, StabilityError) as exc:
        msg = str(exc) if str(exc).startswith("platoon design") else f"platoon design: {exc}"
        print(msg.splitlines()[0], file=sys.stderr)
        return 2
    text = json.dumps(_jsonable(res.to_dict()), indent=2)
    if args.out is not None:
        try:
            _write_folder(res, text, args.out)
        except OSError as exc:
            print(f"platoon design: --out: cannot write {exc.filename or args.out}: {exc.strerror or exc}",
                  file=sys.stderr)
            return 2
    print(text if args.json else _summary(res))
    if args.out is not None and not args.json:
        print(f"wrote {os.path.join(args.out, '')}{{region,poles,string_gain,string_set}}.png and design.json")
    return 0


def _one_line_error(parser: argparse.ArgumentParser):
    def error(message: str):
        print(f"platoon design: {message}", file=sys.stderr)
        raise SystemExit(2)
    return error


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``design`` subcommand on an argparse subparsers object (sets ``func=run``)."""
    p = subparsers.add_parser(
        "design", help="D-stable region of the PD gains (parameter space) and string stability",
        description="Parameter-space D-stability design of the CACC PD gains (paper Figs 11-13) "
                    "and string stability |Gamma(jw)| of the convoy.")
    p.add_argument("--sigma", type=float, default=0.5, help="settling bound: poles at Re s <= -sigma [1/s] (0.5)")
    p.add_argument("--zeta", type=float, default=0.866, help="damping bound, in (0, 1] [-] (0.866: theta 30 deg)")
    p.add_argument("--bandwidth", type=float, default=20.0, help="bandwidth bound: |s| <= omega_max [rad/s] (20)")
    p.add_argument("--kp", type=float, default=NEW_GAINS[0], help="gain kP to analyse [1/s^2] (paper: 0.1609)")
    p.add_argument("--kd", type=float, default=NEW_GAINS[1], help="gain kD to analyse [1/s] (paper: 0.6575)")
    p.add_argument("--headway", type=float, default=PAPER_HEADWAY, help="time headway h [s] (0.6)")
    p.add_argument("--feedforward", choices=FEEDFORWARDS, default=DEFAULT_FEEDFORWARD,
                   help=f"feedforward filter F (default {DEFAULT_FEEDFORWARD})")
    p.add_argument("--lag", type=float, default=PAPER_LAG, help="vehicle lag tau [s] (0.5)")
    p.add_argument("--delay", type=float, default=PAPER_DELAY, help="delay phi [s] (0.1)")
    p.add_argument("--pade", type=_int, default=1, help="Pade order of the delay in the design polynomial (1)")
    p.add_argument("--loop", choices=LOOPS, default="kg",
                   help="design loop: kg = 1 + K G (fits the paper's Fig. 13), hkg = 1 + H K G")
    p.add_argument("--points", type=_int, default=400, help="samples per boundary curve (400)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--out", metavar="DIR", default=None, help="write figures and design.json into DIR")
    p.error = _one_line_error(p)
    p.set_defaults(func=run)
    return p


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m platoon.design_cli``), same flags as ``platoon design``."""
    parser = argparse.ArgumentParser(prog="platoon")
    sub = parser.add_subparsers(dest="command", required=True)
    add_parser(sub)
    args = parser.parse_args(["design"] + list(sys.argv[1:] if argv is None else argv))
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
