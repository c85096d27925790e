"""`platoon` command line: ``simulate`` a scenario, and ``design`` the PD gains.

Thin layer over the library (argument parsing, printing, writing files)::

    platoon simulate SCENARIO [--out DIR] [--json] [--set key=value ...] [--format npz|csv] [--every K]
                     [--no-plot]
    platoon simulate --list [--json]
    platoon show SCENARIO [--set key=value ...] [--json]
    platoon design ...            (see `platoon.design.cli`)

SCENARIO is a YAML file or a packaged scenario name (``fig14``; ``platoon simulate --list``).
``show`` prints the scenario resolved (``extends`` merged, ``--set`` applied, the default
duration filled in) as YAML that can be saved and edited: ``platoon simulate`` of the saved file
gives the same numbers as of the original.
``simulate --out DIR`` writes into DIR (without ``--out`` nothing is written): ``trajectories.npz`` (or .csv;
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
import sys
import time
from pathlib import Path
from typing import Sequence

from typing import TYPE_CHECKING

from profiles.cliutil import add_verbosity, add_version, OneLineParser, Reporter, console_entry, positive_int
from profiles.errors import ProfileError

if TYPE_CHECKING:
    from .response import ConvoyResponse
    from .scenario import Scenario

PROG = "platoon"
#: One line on ``platoon design`` in ``platoon --help`` (also its parser's help, `platoon.design.cli`).
DESIGN_HELP = "D-stable region of the PD gains (parameter space) and string stability"


def _user_errors() -> tuple[type[Exception], ...]:
    """The exceptions that mean bad input (one line each, exit 2); numpy loads with the model."""
    from .composition import ScenarioError
    from .model import PlatoonError

    return ScenarioError, PlatoonError, ProfileError


def load_scenario(*args, **kwargs) -> "Scenario":
    from .scenario import load_scenario as load

    return load(*args, **kwargs)


def to_json(obj) -> str:
    from profiles.output import to_json as dumps

    return dumps(obj)
FORMATS = ("npz", "csv")


def _write_outputs(out: Path, scenario: Scenario, response: ConvoyResponse, doc: dict, fmt: str,
                   plot: bool, every: int = 1) -> None:
    """Write everything into a temporary folder beside `out`, then rename it into place."""
    from profiles.fileio import atomic_dir, atomic_write_text

    from .summary import summary_markdown
    with atomic_dir(out) as tmp:
        if fmt == "csv":
            response.to_csv(tmp / "trajectories.csv", every)
        else:
            response.to_npz(tmp / "trajectories.npz", every)
        atomic_write_text(tmp / "summary.json", to_json(doc) + "\n")
        atomic_write_text(tmp / "summary.md", summary_markdown(doc))
        if plot:
            from profiles.plotting import save_figure

            from .plots import convoy_figure
            save_figure(convoy_figure(response, title=scenario.description or scenario.name), tmp / "convoy.png",
                        dpi=100)


def _listing(as_json: bool) -> int:
    """The packaged scenarios: names, or with ``--json`` name, file and description of each."""
    from .composition import packaged_names

    names = packaged_names()
    if not as_json:
        print("\n".join(names))
        return 0
    rows = []
    for name in names:
        scenario = load_scenario(name)
        rows.append({"name": name, "file": f"{name}.yaml", "description": scenario.description})
    print(to_json(rows))
    return 0


def resolved_config(scenario: Scenario) -> dict:
    """The scenario's configuration, composed and complete: what `platoon show` prints.

    ``extends`` is already merged into ``scenario.config``; the grid's defaults (dt [s], and the
    duration [s] `platoon.simulate.default_duration` gave) are written out, so the result loads
    into the same scenario wherever it is saved. Keys in the order a scenario file lists them.
    """
    cfg = {k: v for k, v in scenario.config.items() if k != "extends"}
    profile = cfg.get("profile", {})
    if profile.get("kind") == "csv" and not Path(str(profile.get("file", ""))).is_absolute():
        # a trace is named relative to the scenario file: keep it found wherever the copy is saved
        cfg["profile"] = {**profile, "file": str((Path(scenario.source).resolve().parent / profile["file"]))}
    cfg["name"] = scenario.name
    cfg["simulation"] = {**cfg.get("simulation", {}), "dt": scenario.dt, "duration": scenario.duration}
    order = ("name", "description", "profile", "platoon", "simulation")
    return {k: cfg[k] for k in (*order, *sorted(set(cfg) - set(order))) if k in cfg}


def _show(args: argparse.Namespace) -> int:
    import yaml

    try:
        scenario = load_scenario(args.scenario, overrides=args.set or [])
    except _user_errors() as exc:
        for line in str(exc).splitlines():
            sys.stderr.write(f"{line}\n")
        return 2
    cfg = resolved_config(scenario)
    if args.json:
        print(to_json(cfg))
        return 0
    sys.stdout.write(f"# {scenario.name}: resolved from {scenario.source} (extends merged, defaults filled in).\n"
                     f"# Save it as a file and edit it; `platoon simulate FILE` gives the same numbers.\n")
    sys.stdout.write(yaml.safe_dump(cfg, sort_keys=False, allow_unicode=True, width=100))
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from .composition import ScenarioError, packaged_names

    say = Reporter.from_args(f"{PROG} simulate", args)
    if args.list:
        try:
            return _listing(args.json)
        except _user_errors() as exc:  # a broken installation
            sys.stderr.write(f"{str(exc).splitlines()[0]}\n")
            return 2
    if args.scenario is None:
        sys.stderr.write(f"{PROG} simulate: error: SCENARIO is required (a YAML file or one of "
                         f"{', '.join(packaged_names())})\n")
        return 2
    try:
        scenario = load_scenario(args.scenario, overrides=args.set or [])
        out = Path(args.out) if args.out else None
        if out is not None and out.exists() and not out.is_dir():
            raise ScenarioError([f"--out {out}: exists and is not a folder"])
        say.progress(f"simulating {scenario.name}: {scenario.platoon.n} vehicles, "
                     f"{round(scenario.duration / scenario.dt) + 1:,} samples of {scenario.dt:g} s")
        t0 = time.perf_counter()
        # without --out only the summary is wanted: no trajectories are kept (memory O(samples))
        response = scenario.simulate(store=out is not None)
        say.detail(f"simulated in {time.perf_counter() - t0:.3f} s")
    except _user_errors() as exc:
        for line in str(exc).splitlines():
            sys.stderr.write(f"{line}\n")
        return 2
    from .summary import summary_document, summary_markdown

    doc = summary_document(scenario, response)
    if out is not None:
        try:
            _write_outputs(out, scenario, response, doc, args.format, not args.no_plot, args.every)
        except OSError as exc:
            if isinstance(exc, BrokenPipeError):  # the reader left (`... | head`): not an error
                raise
            sys.stderr.write(f"--out {out}: cannot write ({exc.strerror or exc})\n")
            return 2
    if args.json:
        print(to_json(doc))
    else:
        sys.stdout.write(summary_markdown(doc))
    if out is not None:
        say.note(f"wrote {out}/")  # on stderr: stdout is the table or the JSON
    return 0


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The ``platoon`` parser with its subcommands.

    ``design``'s options need the model's defaults (numpy); they are added only when `argv` asks
    for that subcommand, so ``platoon --help`` and ``platoon simulate`` do not load them. Without
    `argv` (a caller who will parse its own list), the full parser is built.
    """
    parser = OneLineParser(prog=PROG, description="CACC convoy simulation and PD gain design "
                                                   "(after Tamilarasan & Guvenc, SAE 2017-01-0111).")
    add_version(parser)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    p = sub.add_parser("simulate", help="simulate a scenario and write trajectories, a figure and a summary",
                       description="Simulate a convoy scenario (YAML file or packaged name such as fig14).")
    p.add_argument("scenario", nargs="?", help="YAML file or packaged scenario name (see --list)")
    p.add_argument("--out", metavar="DIR", help="write trajectories, convoy.png and the summary into DIR "
                                                "(without it only the summary is printed)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--set", metavar="KEY=VALUE", action="append",
                   help="override a scenario key, e.g. --set platoon.controller.headway=0.3 (repeatable)")
    p.add_argument("--format", choices=FORMATS, default="npz", help="trajectory file format (default npz)")
    p.add_argument("--every", type=positive_int, default=1, metavar="K",
                   help="write every K-th sample of the trajectories (default 1: all; summaries use all)")
    p.add_argument("--no-plot", action="store_true", help="do not draw convoy.png")
    p.add_argument("--list", action="store_true", help="list the packaged scenarios (with --json: and their "
                                                        "descriptions) and exit")
    add_verbosity(p)
    p.set_defaults(func=_simulate)
    s = sub.add_parser("show", help="print a scenario resolved (extends merged, --set applied) as YAML to copy",
                       description="Print a scenario (YAML file or packaged name) with extends merged, --set "
                                   "applied and the defaults filled in, as YAML that loads into the same scenario.")
    s.add_argument("scenario", help="YAML file or packaged scenario name (see platoon simulate --list)")
    s.add_argument("--set", metavar="KEY=VALUE", action="append",
                   help="override a scenario key before printing (repeatable)")
    s.add_argument("--json", action="store_true", help="print the resolved configuration as JSON")
    s.set_defaults(func=_show)
    words = [w for w in (argv or []) if not w.startswith("-")]
    if argv is not None and (not words or words[0] != "design"):
        sub.add_parser("design", help=DESIGN_HELP, add_help=False)  # listed; built when asked for
        return parser
    try:
        from .design import cli as design_cli
    except ImportError as exc:  # the design subcommand is optional; simulate must work without it
        if exc.name not in (f"{__package__}.design", f"{__package__}.design.cli"):
            raise
    else:
        design_cli.add_parser(sub)
    return parser


@console_entry
def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``platoon`` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser(argv).parse_args(argv)
    return int(args.func(args) or 0)


__all__ = ["main", "build_parser"]
