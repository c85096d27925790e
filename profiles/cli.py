"""`profiles` command line: list, show, export and tabulate lead velocity profiles.

Thin layer over the library: argument parsing and printing only. Every user error is one line
on stderr naming the flag or file and the allowed range, with exit status 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from typing import TYPE_CHECKING

from . import defaults
from .cliutil import add_version, OneLineParser, console_entry, ranged
from .errors import ProfileError

if TYPE_CHECKING:
    from .profile import VelocityProfile

PROG = "profiles"


def _add_profile_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="?", help="step, ramp, smooth (alias cubic), or a drive cycle (see `profiles list`)")
    p.add_argument("--csv", metavar="FILE", help="a speed trace CSV instead of NAME (header time_s,speed_mps|kmh|mph)")
    p.add_argument("--distance", type=ranged("distance"), default=defaults.PAPER_DISTANCE, help="distance between stop signs [m] (default 720)")
    p.add_argument("--vmax", type=ranged("vmax"), default=defaults.PAPER_VMAX, help="speed limit [m/s] (default 15.4)")
    p.add_argument("--accel", type=ranged("accel"), help="ramp: acceleration [m/s^2] (default 1.72; the paper's text: 3)")
    p.add_argument("--decel", type=ranged("decel"), help="ramp: deceleration [m/s^2] (default = --accel)")
    p.add_argument("--peak-accel", type=ranged("peak_accel"), help="smooth: peak acceleration of the rise [m/s^2] (default 1.72)")
    p.add_argument("--peak-decel", type=ranged("peak_decel"), help="smooth: peak deceleration of the fall [m/s^2]")
    p.add_argument("--rise-time", type=ranged("rise_time"), help="smooth: duration of the rise [s]")
    p.add_argument("--fall-time", type=ranged("fall_time"), help="smooth: duration of the fall [s]")
    p.add_argument("--dt", type=ranged("dt"), default=defaults.DEFAULT_DT, help="grid step [s] (default 0.001)")
    p.add_argument("--speed-unit", choices=sorted(defaults.SPEED_UNITS), help="CSV speed unit if its header does not say")
    p.add_argument("--method", choices=defaults.CYCLE_METHODS, default="smoothed",
                   help="how 1 Hz cycle data reach the grid (default smoothed; see profiles.cycles)")


def build_profile(args: argparse.Namespace) -> VelocityProfile:
    """The profile the command line asks for (raises ProfileError naming the flag)."""
    from . import analytic, cycles  # here, not at import: --help needs no numpy

    if (args.name is None) == (args.csv is None):
        raise ProfileError("NAME or --csv: give exactly one (a profile name, a cycle name, or --csv FILE)")
    given = {flag: getattr(args, flag.replace("-", "_")) for flag in
             ("accel", "decel", "peak-accel", "peak-decel", "rise-time", "fall-time")}
    name = None if args.name is None else args.name.lower()
    allowed = {"ramp": ("accel", "decel"), "smooth": ("peak-accel", "peak-decel", "rise-time", "fall-time")}
    kind = "smooth" if name == "cubic" else name
    for flag, val in given.items():
        if val is not None and flag not in allowed.get(kind or "", ()):
            owner = "ramp" if flag in allowed["ramp"] else "smooth"
            raise ProfileError(f"--{flag}: applies to the {owner} profile only, not to {name or args.csv}")
    if args.csv is not None:
        return cycles.load(Path(args.csv), args.dt, speed_unit=args.speed_unit, method=args.method)
    if kind == "step":
        return analytic.step(args.distance, args.vmax, dt=args.dt)
    if kind == "ramp":
        kw = {k: v for k, v in (("accel", args.accel), ("decel", args.decel)) if v is not None}
        return analytic.ramp(args.distance, args.vmax, dt=args.dt, **kw)
    if kind == "smooth":
        return analytic.cubic(args.distance, args.vmax, peak_accel=args.peak_accel, peak_decel=args.peak_decel,
                              rise_time=args.rise_time, fall_time=args.fall_time, dt=args.dt)
    if name in cycles.names():
        return cycles.load(name, args.dt, method=args.method)
    raise ProfileError(f"NAME: unknown profile {args.name!r}; choose step, ramp, smooth, cubic, "
                       f"{', '.join(cycles.names())}, or give --csv FILE")


def _show_lines(prof: VelocityProfile) -> list[str]:
    from .output import format_value

    s = prof.summary()
    travel = s["travel_time_s"]
    rows = [
        ("travel time", "does not stop" if travel is None else format_value(travel, spec=".3f"), "s"),
        ("duration", format_value(s["duration_s"], spec=".3f"), "s"),
        ("distance", format_value(s["distance_m"], spec=".3f"), "m"),
        ("peak speed", format_value(s["peak_speed_mps"], spec=".3f"), "m/s"),
        ("peak acceleration", format_value(s["peak_accel_mps2"], spec=".4f"), "m/s^2"),
        ("peak deceleration", format_value(s["peak_decel_mps2"], spec=".4f"), "m/s^2"),
        ("peak jerk", format_value(s["peak_jerk_mps3"], spec=".4f"), "m/s^3"),
        ("RMS jerk", format_value(s["rms_jerk_mps3"], spec=".4f"), "m/s^3"),
        ("integral of jerk^2", format_value(s["jerk_sq_integral_m2ps5"], spec=".4f"), "m^2/s^5"),
        ("VDV (1-32 Hz band)", format_value(s["vdv_mps175"], spec=".4f"), "m/s^1.75"),
    ]
    lines = [f"{prof.name} profile"]
    lines += [f"  {label:<20} {value:>12} {unit}" for label, value, unit in rows]
    vmax = prof.meta.get("vmax_mps")
    if vmax is not None and not prof.meta.get("reaches_vmax", True):
        lines.append(f"  note: the distance is too short to reach vmax = {vmax:g} m/s; "
                     f"the peak reached is {prof.meta.get('peak_speed_reached_mps', prof.peak_speed):.3f} m/s")
    if prof.smoothness is not None and prof.smoothness < 2:
        what = "speed" if prof.smoothness == 0 else "acceleration"
        lines.append(f"  note: the {what} jumps, so measures of its derivative are unbounded (inf)")
    return lines


#: The analytic profiles of `profiles list`: name and what it is.
ANALYTIC = (("step", "speed limit reached instantly: the theoretical fastest (paper's reference)"),
            ("ramp", "constant acceleration, cruise, constant deceleration (--accel, --decel)"),
            ("smooth", "cubic-polynomial rise and fall, alias cubic (--peak-accel or --rise-time, ...)"))


def cmd_list(args: argparse.Namespace) -> int:
    from . import cycles
    from .output import to_json

    drive = []
    for name in cycles.names():
        prof = cycles.load(name, dt=0.1)
        drive.append({"name": name, "duration_s": prof.duration, "distance_m": prof.distance,
                      "peak_speed_mps": prof.peak_speed})
    if args.json:
        print(to_json({"analytic": [{"name": n, "description": d} for n, d in ANALYTIC], "cycles": drive}))
        return 0
    print("analytic profiles (rest to rest over --distance under --vmax):")
    for name, text in ANALYTIC:
        print(f"  {name:<8} {text}")
    print("drive cycles (1 Hz schedules, see profiles/data/cycles/README.md):")
    for c in drive:
        print(f"  {c['name']:<8} {c['duration_s']:7.0f} s  {c['distance_m'] / 1609.344:6.2f} mi  "
              f"peak {c['peak_speed_mps'] / 0.44704:5.1f} mph")
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    from .output import to_json, unbounded_keys

    prof = build_profile(args)
    if args.plot:
        from .plotting import profile_figure, save_figure

        save_figure(profile_figure([prof], title=f"{prof.name} profile"), args.plot)
    if args.json:
        s = prof.summary()
        print(to_json({**s, "unbounded": unbounded_keys(s)}))
    else:
        print("\n".join(_show_lines(prof)))
        if args.plot:  # on stderr: stdout holds the table
            sys.stderr.write(f"profiles show: wrote {args.plot}\n")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    out = Path(args.out)
    if out.suffix.lower() not in (".csv", ".json"):
        raise ProfileError(f"--out: must end in .csv or .json, got {args.out!r}")
    prof = build_profile(args)
    if out.suffix.lower() == ".csv":
        prof.to_csv(out)
    else:
        prof.to_json(out)
    sys.stderr.write(f"profiles export: wrote {out} ({prof.n_samples} samples, {prof.name})\n")
    return 0


def cmd_table2(args: argparse.Namespace) -> int:
    from . import analytic
    from .output import format_value, to_json, unbounded_keys

    rows = analytic.table2()
    if args.json:
        print(to_json([{**r, "unbounded": unbounded_keys(r)} for r in rows]))
        return 0
    print("Table 2: time to cover 720 m under 15.4 m/s (paper beside this toolkit's defaults)")
    print(f"  {'profile':<8} {'paper [s]':>10} {'ours [s]':>10} {'diff [%]':>9} {'peak a [m/s^2]':>15} {'peak jerk [m/s^3]':>18}")
    for r in rows:
        print(f"  {r['profile']:<8} {format_value(r['paper_time_s'], spec='.4f'):>10} "
              f"{format_value(r['travel_time_s'], spec='.3f'):>10} {format_value(r['difference_pct'], spec='.2f'):>9} "
              f"{format_value(r['peak_accel_mps2'], spec='.3f'):>15} {format_value(r['peak_jerk_mps3'], spec='.3f'):>18}")
    print("  ours: arrival at rest on the 1 ms grid (profiles.rest);")
    print("  defaults: ramp and smooth share a peak acceleration of 1.72 m/s^2, derived from the paper's ramp time;")
    print("  no profile under 15.4 m/s covers 720 m in less than 720/15.4 = 46.753 s (see profiles.analytic)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog=PROG, description="Lead-vehicle velocity profiles between two stop signs "
                                                  "(Tamilarasan & Guvenc, SAE 2017-01-0111).")
    add_version(parser)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    p = sub.add_parser("list", help="the analytic profiles and drive cycles available")
    p.add_argument("--json", action="store_true", help="print one JSON object (analytic profiles, drive cycles)")
    p.set_defaults(func=cmd_list)
    p = sub.add_parser("show", help="headline numbers of one profile")
    _add_profile_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="also write a 4-panel figure")
    p.set_defaults(func=cmd_show)
    p = sub.add_parser("export", help="write one profile's samples as CSV or JSON")
    _add_profile_options(p)
    p.add_argument("--out", required=True, metavar="FILE.csv|FILE.json", help="output file")
    p.set_defaults(func=cmd_export)
    p = sub.add_parser("table2", help="the paper's Table 2 beside ours")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_table2)
    from . import optimise_cli  # casadi is imported only when the subcommand runs

    optimise_cli.add_parser(sub)
    return parser


@console_entry
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `profiles` console script; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except ProfileError as exc:
        sys.stderr.write(f"{PROG} {args.command}: error: {exc}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"{PROG} {args.command}: interrupted; nothing written\n")
        return 130
    except OSError as exc:  # an unwritable --out or --plot: a user error, not a crash
        if isinstance(exc, BrokenPipeError):  # the reader left (`... | head`): not an error
            raise
        sys.stderr.write(f"{PROG} {args.command}: error: cannot write {exc.filename or ''}: {exc.strerror or exc}\n")
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
