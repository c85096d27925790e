"""Start-up of the command lines: `--help`, `--version`, `platoon simulate fig16 --json` and
`profiles optimise --distance 720 --vmax 15.4`, a former version of the package against this one
in the same run (issue 15: --help <= 0.3 s, simulate --json <= 1.0 s, optimise <= 1.5 s end to end).

The former version is extracted from git (``--rev``, default d696061: before the lazy imports)
into a temporary folder put first on the path, so both run with this environment's
dependencies; each command is run alternately old / new, after one warm-up run each (which
fills numba's cache, the machine-code cache of `profiles._machine_code` and the bytecode), and
the medians of wall time and CPU time (user + system, of the command's process) are printed
with their ratios. The commands that run compiled kernels are also timed on this tree with an
empty machine-code cache ("cold": numba loads its own cache, and the kernels' machine code is
written again), against the former version's warm start. Bytecode is written and used as by an
installed package unless ``--no-bytecode`` (PYTHONDONTWRITEBYTECODE=1 and an empty
PYTHONPYCACHEPREFIX: every module, the standard library's too, compiled from source each run). Run by hand: ``python benchmarks/bench_cli.py [--rev REV] [--repeat N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _timing import extract_revision  # benchmarks/ is sys.path[0] when run as a script

ROOT = Path(__file__).resolve().parent.parent
SIMULATE = ["simulate", "fig16", "--json"]
OPTIMISE = ["optimise", "--distance", "720", "--vmax", "15.4"]
#: (label, module, arguments, whether it runs compiled kernels)
CASES = (("profiles --help", "profiles", ["--help"], False), ("platoon --help", "platoon", ["--help"], False),
         ("evaluation --help", "evaluation", ["--help"], False),
         ("profiles --version", "profiles", ["--version"], False),
         ("platoon --version", "platoon", ["--version"], False),
         ("evaluation --version", "evaluation", ["--version"], False),
         ("platoon simulate fig16 --json", "platoon", SIMULATE, True),
         ("profiles optimise --distance 720 --vmax 15.4", "profiles", OPTIMISE, True))


def run(root: Path, module: str, args: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall time [s], CPU time [s]: user + system) of one process running `module`'s CLI with
    `args`, its packages from `root`."""
    code = (f"import sys; sys.path.insert(0, {str(root)!r}); from {module}.cli import main; "
            f"sys.exit(main({args!r}))")
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            cwd=tempfile.gettempdir(), env={**env, "PYTHONPATH": str(root)})
    _, _, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = 0  # reaped by wait4
    return wall, usage.ru_utime + usage.ru_stime


def _row(label: str, before: list[tuple[float, float]], after: list[tuple[float, float]]) -> str:
    (bw, bc), (aw, ac) = ((statistics.median(w for w, _ in runs), statistics.median(c for _, c in runs))
                          for runs in (before, after))
    return f"  {label:48} {bw:7.3f} {aw:7.3f} {bw / aw:5.1f}x   {bc:7.3f} {ac:7.3f} {bc / ac:5.1f}x"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rev", default="d696061", help="the former version (a git revision)")
    ap.add_argument("--repeat", type=int, default=5, help="alternating runs of each command (median)")
    ap.add_argument("--cold-repeat", type=int, default=2, help="runs with an empty machine-code cache")
    ap.add_argument("--no-bytecode", action="store_true", help="compile every module from source, each run")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "old").mkdir()
        old = extract_revision(args.rev, Path(tmp) / "old")
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        if args.no_bytecode:  # bytecode already written elsewhere would be read: look for it in an empty folder
            env.update(PYTHONDONTWRITEBYTECODE="1", PYTHONPYCACHEPREFIX=str(Path(tmp) / "no-bytecode"))
        warm = {**env, "PROFILES_KERNEL_CACHE": str(Path(tmp) / "kernels")}
        print(f"command start-up, {args.rev} against this tree, medians of {args.repeat} alternating runs "
              f"(bytecode {'off' if args.no_bytecode else 'on'}); load average {os.getloadavg()[0]:.1f}")
        print(f"  {'command':48} {'wall: before':>12} {'after':>7} {'ratio':>6}   {'CPU: before':>11} {'after':>7} "
              f"{'ratio':>6}  [s]")
        for label, module, argv, kernels in CASES:
            run(old, module, argv, env), run(ROOT, module, argv, warm)  # warm-up: caches and bytecode
            before, after = [], []
            for _ in range(args.repeat):
                before.append(run(old, module, argv, env))
                after.append(run(ROOT, module, argv, warm))
            print(_row(label, before, after))
            if kernels and args.cold_repeat > 0:
                cold = []
                for i in range(args.cold_repeat):
                    empty = {**env, "PROFILES_KERNEL_CACHE": str(Path(tmp) / f"empty-{label.split()[1]}-{i}")}
                    cold.append(run(ROOT, module, argv, empty))
                print(_row("  (cold: empty machine-code cache)", before, cold))


if __name__ == "__main__":
    main()
