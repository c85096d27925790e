"""``platoon design``: the parameter-space D-stable region of the PD gains, and string stability.

Thin argparse layer over `platoon.design.study.run_design` and `platoon.design.plots.design_figures`;
``platoon/cli.py`` registers it through ``add_parser(subparsers)``. Usage::

    platoon design --sigma 0.5 --zeta 0.866 --omega-max 20 [--kp 0.1609 --kd 0.6575]
                   [--headway 0.6] [--feedforward filtered] [--lag 0.5] [--delay 0.1]
                   [--pade-order 1] [--loop kg|hkg] [--n-points 400] [--json] [--out DIR]

Every flag is named as the library parameter it sets (``--omega-max`` is ``DSpec.omega_max``,
``--pade-order`` is ``pade_order``...), so a library error names the flag too. Bad input gets
one line on stderr naming it and the allowed range, exit status 2, and nothing is written.
``--out DIR`` writes region.png (Fig. 12 style), poles.png (Fig. 13 style), string_gain.png,
string_set.png and design.json into a temporary folder beside DIR, then renames it into place.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

from profiles.cliutil import OneLineParser, Reporter, add_verbosity, in_range, integer
from profiles.fileio import atomic_dir
from profiles.output import to_json
from profiles.plotting import save_figure

from ..cli import DESIGN_HELP
from ..model import DEFAULT_FEEDFORWARD, FEEDFORWARDS, NEW_GAINS, Controller, PlatoonError, Vehicle
from .plots import design_figures
from .region import PAPER_OMEGA_MAX, PAPER_SIGMA, PAPER_ZETA, DSpec
from .stability import (DELAY_RANGE, HEADWAY_RANGE, KD_RANGE, KP_RANGE, LAG_RANGE, LOOPS, MAX_N_POINTS,
                        OMEGA_MAX_RANGE, SIGMA_RANGE, ZETA_RANGE, DesignError)
from .study import run_design

PROG = "platoon design"
_VEHICLE = Vehicle()
_CONTROLLER = Controller.new()


def _fmt_poles(poles) -> str:
    return ", ".join(f"{p.real:.4f}" + (f"{p.imag:+.4f}j" if abs(p.imag) > 0 else "") for p in poles)


def _summary(res) -> str:
    d = res.to_dict()
    sp, reg, poly, ctl = res.region.spec, res.region, res.region.polynomial, res.controller
    loop = "1 + K G" if poly.loop == "kg" else f"1 + H K G (h = {poly.headway:g} s)"
    out = [f"D-region: Re s <= -{sp.sigma:g} 1/s, damping >= {sp.zeta:g} (theta {math.degrees(sp.theta):.2f} deg), "
           f"|s| <= {sp.omega_max:g} rad/s",
           f"design loop {loop}, Pade order {poly.pade_order} (degree {poly.degree}), tau {res.vehicle.lag:g} s, "
           f"phi {res.vehicle.delay:g} s"]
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
        return [f"{title}: kP {g.kp:.4f} 1/s^2, kD {g.kd:.4f} 1/s -> {'inside' if g.inside else 'OUTSIDE'} D",
                f"  poles (Pade): {_fmt_poles(g.poles)}",
                f"  poles (exact delay, dominant): {_fmt_poles(g.exact_poles)}",
                f"  margins: settling {m['settling_margin_1ps']:+.4f} 1/s; damping {m['min_damping']:.4f} "
                f"({m['damping_margin']:+.4f}, {m['angle_margin_deg']:+.3f} deg); max |s| {m['max_modulus_radps']:.4f} "
                f"rad/s ({m['bandwidth_margin_radps']:+.4f})"]

    out += gains_block("paper gains", res.paper)
    if (res.gains.kp, res.gains.kd) != (res.paper.kp, res.paper.kd):
        out += gains_block("given gains", res.gains)
    if res.recommended is not None:
        out += gains_block("recommended", res.recommended)
        out.append(f"  criterion: {res.recommended_criterion}; score {res.recommended_score:.4g}")
    ss = res.string
    hmin = "none up to 20 s" if math.isinf(res.min_headway) else f"{res.min_headway:.4f} s"
    out.append(f"string stability (kP {ctl.kp:g}, kD {ctl.kd:g}, h {ctl.headway:g} s, feedforward "
               f"{ctl.feedforward}): sup|Gamma| {ss.peak_gain:.4f} at {ss.peak_freq:.4g} rad/s -> "
               f"{'string stable' if ss.string_stable else 'NOT string stable'}; minimum string-stable headway {hmin}")
    return "\n".join(out)


def _write_folder(res, text: str, out: str) -> None:
    """Figures and design.json into a temporary folder beside `out`, then renamed into place."""
    with atomic_dir(out) as tmp:
        for name, fig in design_figures(res).items():
            save_figure(fig, tmp / f"{name}.png")
        (tmp / "design.json").write_text(text + "\n", encoding="utf-8")


def _fail(message: str) -> int:
    print(f"{PROG}: error: {'; '.join(message.splitlines())}", file=sys.stderr)
    return 2


def run(args) -> int:
    """Execute ``platoon design`` for parsed ``args``; returns the exit status."""
    say = Reporter.from_args(PROG, args)
    try:
        spec = DSpec(args.sigma, args.zeta, args.omega_max)
        vehicle = Vehicle(lag=args.lag, delay=args.delay)
        controller = Controller(kp=args.kp, kd=args.kd, headway=args.headway, feedforward=args.feedforward)
        say.progress(f"D-region boundaries ({args.n_points} points a curve), poles and string stability")
        t0 = time.perf_counter()
        res = run_design(spec, vehicle, controller, loop=args.loop, pade_order=args.pade_order,
                         n_points=args.n_points)
        say.detail(f"analysed in {time.perf_counter() - t0:.2f} s")
    except (DesignError, PlatoonError) as exc:
        return _fail(str(exc))
    except KeyboardInterrupt:
        return _fail("interrupted; nothing written")
    text = to_json(res.to_dict())
    if args.out is not None:
        say.progress(f"drawing the figures into {args.out}")
        try:
            _write_folder(res, text, args.out)
        except OSError as exc:
            if isinstance(exc, BrokenPipeError):  # the reader left (`... | head`): not an error
                raise
            return _fail(f"--out: cannot write {exc.filename or args.out}: {exc.strerror or exc}")
        except KeyboardInterrupt:
            return _fail(f"--out {args.out}: interrupted; nothing written")
    print(text if args.json else _summary(res))
    if args.out is not None:  # on stderr: stdout holds the summary or the JSON
        say.note(f"wrote {os.path.join(args.out, '')}{{region,poles,string_gain,string_set}}.png and design.json")
    return 0


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``design`` subcommand on an argparse subparsers object (sets ``func=run``)."""
    p = subparsers.add_parser(
        "design", help=DESIGN_HELP,
        description="Parameter-space D-stability design of the CACC PD gains (paper Figs 11-13) "
                    "and string stability |Gamma(jw)| of the convoy.")
    p.add_argument("--sigma", type=in_range(SIGMA_RANGE), default=PAPER_SIGMA,
                   help=f"settling bound: poles at Re s <= -sigma [1/s] ({PAPER_SIGMA:g})")
    p.add_argument("--zeta", type=in_range(ZETA_RANGE), default=PAPER_ZETA,
                   help=f"damping bound, in (0, 1] [-] ({PAPER_ZETA:g}: theta 30 deg)")
    p.add_argument("--omega-max", "--bandwidth", type=in_range(OMEGA_MAX_RANGE), default=PAPER_OMEGA_MAX,
                   help=f"bandwidth bound: |s| <= omega_max [rad/s], > sigma ({PAPER_OMEGA_MAX:g})")
    p.add_argument("--kp", type=in_range(KP_RANGE), default=NEW_GAINS["kp"],
                   help=f"gain kP to analyse [1/s^2] (paper: {NEW_GAINS['kp']:g})")
    p.add_argument("--kd", type=in_range(KD_RANGE), default=NEW_GAINS["kd"],
                   help=f"gain kD to analyse [1/s] (paper: {NEW_GAINS['kd']:g})")
    p.add_argument("--headway", type=in_range(HEADWAY_RANGE), default=_CONTROLLER.headway,
                   help=f"time headway h [s] ({_CONTROLLER.headway:g})")
    p.add_argument("--feedforward", choices=FEEDFORWARDS, default=DEFAULT_FEEDFORWARD,
                   help=f"feedforward filter F (default {DEFAULT_FEEDFORWARD})")
    p.add_argument("--lag", type=in_range(LAG_RANGE), default=_VEHICLE.lag, help=f"vehicle lag tau [s] ({_VEHICLE.lag:g})")
    p.add_argument("--delay", type=in_range(DELAY_RANGE), default=_VEHICLE.delay,
                   help=f"delay phi [s] ({_VEHICLE.delay:g})")
    p.add_argument("--pade-order", "--pade", type=integer(1, 12), default=1,
                   help="Pade order of the delay in the design polynomial (1)")
    p.add_argument("--loop", choices=LOOPS, default="kg",
                   help="design loop: kg = 1 + K G (fits the paper's Fig. 13), hkg = 1 + H K G")
    p.add_argument("--n-points", "--points", type=integer(8, MAX_N_POINTS), default=400, help="samples per boundary curve (400)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--out", metavar="DIR", default=None, help="write figures and design.json into DIR")
    add_verbosity(p)
    p.set_defaults(func=run)
    return p


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m platoon.design.cli``), same flags as ``platoon design``."""
    parser = OneLineParser(prog="platoon")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    add_parser(sub)
    args = parser.parse_args(["design"] + list(sys.argv[1:] if argv is None else argv))
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
