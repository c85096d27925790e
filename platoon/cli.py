"""`platoon` command line: ``simulate`` a scenario, and ``design`` the PD gains.

Thin layer over the library (argument parsing, printing, writing files)::

    platoon simulate SCENARIO [--out DIR] [--json] [--set key=value ...] [--format npz|csv] [--every K]
                     [--no-plot]
    platoon design ...            (see `platoon.design_cli`)

SCENARIO is a YAML file or a packaged scenario name (``fig14``; ``platoon simulate --list``).
``simulate`` writes into DIR (default ``out/<scenario name>``): ``trajectories.npz`` (or .csv;
columns ``time_s``, ``lead_*``, ``x1_m``, ``v1_mps``, ``a1_mps2``, ``j1_mps3``, ``u1_mps2``, ``gap1_m``,
``spacing_error1_m``, ... per vehicle), ``convoy.png`` (position, velocity, acceleration and jerk
of every vehicle, like the paper's Fig. 14) and ``summary.json`` / ``summary.md`` (per vehicle:
peak acceleration and deceleration, peak jerk in m/s^3 and in the paper's per-ms convention, min
gap, arrival time; the string amplification of peak acceleration, last vehicle over first). The
folder is written beside DIR under a temporary name and renamed into place, so a failed run leaves
no partial output. It prints the summary table, or with ``--json`` the summary object.

Every user error (scenario key, value, file) is one line on stderr naming the file and key, and
the exit status is 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, Sequence

from profiles.cliutil import OneLineParser, console_entry, positive_int
from profiles.errors import ProfileError
from profiles.fileio import atomic_dir, atomic_write_text

from .model import PlatoonError
from .scenario import Scenario, ScenarioError, load_scenario, packaged_names
from .response import ConvoyResponse

PROG = "platoon"
FORMATS = ("npz", "csv")


def _finite(value: Any) -> Any:
    """JSON-ready: infinite or NaN floats become null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


def summary_document(scenario: Scenario, response: ConvoyResponse) -> dict[str, Any]:
    """The summary object printed by ``--json`` and written as summary.json (units in the keys)."""
    lead = scenario.profile
    ctl = [{"kp": c.kp, "kd": c.kd, "headway_s": c.headway, "feedforward": c.feedforward}
           for c in scenario.platoon.controllers]
    doc = {
        "scenario": scenario.name,
        "source": scenario.source,
        "description": scenario.description,
        "dt_s": scenario.dt,
        "duration_s": scenario.duration,
        "n_vehicles": scenario.platoon.n,
        "lead_mode": scenario.platoon.lead,
        "controller": ctl[0] if all(c == ctl[0] for c in ctl) else ctl,
        "lead_profile": {"name": lead.name, "travel_time_s": lead.travel_time, "distance_m": lead.distance,
                         "peak_speed_mps": lead.peak_speed, "peak_accel_mps2": lead.peak_accel,
                         "peak_decel_mps2": lead.peak_decel},
        "string_amplification_peak_accel": response.string_amplification,
        "any_collision": bool(response.collided.any()),
        "vehicles": response.summary(),
    }
    return _finite(doc)


def _fmt(v: Any, spec: str) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return format(v, spec)


_TABLE = (("vehicle", "vehicle", "d"), ("peak accel [m/s^2]", "peak_accel_mps2", ".3f"),
          ("peak decel [m/s^2]", "peak_decel_mps2", ".3f"), ("peak jerk [m/s^3]", "peak_jerk_mps3", ".3f"),
          ("peak jerk [m/s^2 per ms]", "peak_jerk_per_ms", ".3e"), ("min gap [m]", "min_gap_m", ".3f"),
          ("collided", "collided", ""), ("arrival [s]", "arrival_time_s", ".3f"))


def summary_markdown(doc: dict[str, Any]) -> str:
    """The summary as a Markdown table (what ``simulate`` prints and writes as summary.md)."""
    lines = [f"# {doc['scenario']}", "", doc["description"] or "", "",
             f"dt = {doc['dt_s']:g} s, duration = {doc['duration_s']:g} s, lead: {doc['lead_mode']}, "
             f"string amplification of peak acceleration (last / first) = "
             f"{_fmt(doc['string_amplification_peak_accel'], '.3f')}", "",
             "| " + " | ".join(h for h, _, _ in _TABLE) + " |",
             "|" + "|".join("---:" for _ in _TABLE) + "|"]
    for row in doc["vehicles"]:
        lines.append("| " + " | ".join(_fmt(row[k], spec) for _, k, spec in _TABLE) + " |")
    return "\n".join(lines) + "\n"


def _write_outputs(out: Path, scenario: Scenario, response: ConvoyResponse, doc: dict, fmt: str,
                   plot: bool, every: int = 1) -> None:
    """Write everything into a temporary folder beside `out`, then rename it into place."""
    with atomic_dir(out) as tmp:
        if fmt == "csv":
            response.to_csv(tmp / "trajectories.csv", every)
        else:
            response.to_npz(tmp / "trajectories.npz", every)
        atomic_write_text(tmp / "summary.json", json.dumps(doc, indent=2) + "\n")
        atomic_write_text(tmp / "summary.md", summary_markdown(doc))
        if plot:
            from profiles.plotting import save_figure

            from .plots import convoy_figure
            save_figure(convoy_figure(response, title=scenario.description or scenario.name), tmp / "convoy.png",
                        dpi=100)


def _simulate(args: argparse.Namespace) -> int:
    if args.list:
        print("\n".join(packaged_names()))
        return 0
    if args.scenario is None:
        sys.stderr.write(f"{PROG} simulate: error: SCENARIO is required (a YAML file or one of "
                         f"{', '.join(packaged_names())})\n")
        return 2
    try:
        scenario = load_scenario(args.scenario, overrides=args.set or [])
        out = Path(args.out) if args.out else Path("out") / scenario.name
        if out.exists() and not out.is_dir():
            raise ScenarioError([f"--out {out}: exists and is not a folder"])
        response = scenario.simulate(store=True)
    except (ScenarioError, PlatoonError, ProfileError) as exc:
        for line in str(exc).splitlines():
            sys.stderr.write(f"{line}\n")
        return 2
    doc = summary_document(scenario, response)
    try:
        _write_outputs(out, scenario, response, doc, args.format, not args.no_plot, args.every)
    except OSError as exc:
        sys.stderr.write(f"--out {out}: cannot write ({exc.strerror or exc})\n")
        return 2
    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        sys.stdout.write(summary_markdown(doc))
        print(f"\nwrote {out}/")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``platoon`` parser with its subcommands."""
    parser = OneLineParser(prog=PROG, description="CACC convoy simulation and PD gain design "
                                                   "(after Tamilarasan & Guvenc, SAE 2017-01-0111).")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    p = sub.add_parser("simulate", help="simulate a scenario and write trajectories, a figure and a summary",
                       description="Simulate a convoy scenario (YAML file or packaged name such as fig14).")
    p.add_argument("scenario", nargs="?", help="YAML file or packaged scenario name (see --list)")
    p.add_argument("--out", metavar="DIR", help="output folder (default out/<scenario name>)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--set", metavar="KEY=VALUE", action="append",
                   help="override a scenario key, e.g. --set platoon.controller.headway=0.3 (repeatable)")
    p.add_argument("--format", choices=FORMATS, default="npz", help="trajectory file format (default npz)")
    p.add_argument("--every", type=positive_int, default=1, metavar="K",
                   help="write every K-th sample of the trajectories (default 1: all; summaries use all)")
    p.add_argument("--no-plot", action="store_true", help="do not draw convoy.png")
    p.add_argument("--list", action="store_true", help="list the packaged scenarios and exit")
    p.set_defaults(func=_simulate)
    try:
        from . import design_cli
    except ImportError as exc:  # the design subcommand is optional; simulate must work without it
        if exc.name not in (f"{__package__}.design_cli", f"{__package__}.design", f"{__package__}.stability"):
            raise
    else:
        design_cli.add_parser(sub)
    return parser


@console_entry
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``platoon`` console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    return int(args.func(args) or 0)


__all__ = ["main", "build_parser", "summary_document", "summary_markdown"]
