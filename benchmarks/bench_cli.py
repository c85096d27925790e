"""Start-up of the command lines: `--help`, `--version` and `platoon simulate fig16 --json`, a
former version of the package against this one in the same run (issue 15: --help <= 0.3 s,
simulate --json <= 1.0 s end to end).

The former version is extracted from git (``--rev``, default d696061: before the lazy imports)
into a temporary folder put first on the path, so both run with this environment's
dependencies; each command is run alternately old / new and the medians of wall time printed.
Run by hand: ``python benchmarks/bench_cli.py [--rev REV] [--repeat N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CASES = (("profiles --help", "profiles", ["--help"]), ("platoon --help", "platoon", ["--help"]),
         ("evaluation --help", "evaluation", ["--help"]), ("profiles --version", "profiles", ["--version"]),
         ("platoon --version", "platoon", ["--version"]), ("evaluation --version", "evaluation", ["--version"]),
         ("platoon simulate fig16 --json", "platoon", ["simulate", "fig16", "--json"]))


def extract(rev: str, into: Path) -> Path:
    """The packages (and scenarios) of `rev`, unpacked into `into`."""
    archive = into / "old.tar"
    with open(archive, "wb") as f:
        subprocess.run(["git", "-C", str(ROOT), "archive", rev, "profiles", "platoon", "evaluation", "scenarios"],
                       stdout=f, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    return into


def wall(root: Path, module: str, args: list[str]) -> float:
    """Wall time [s] of one process running `module`'s CLI with `args`, its packages from `root`."""
    code = (f"import sys; sys.path.insert(0, {str(root)!r}); from {module}.cli import main; "
            f"sys.exit(main({args!r}))")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   cwd=tempfile.gettempdir(), env={**os.environ, "PYTHONPATH": str(root)})
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rev", default="d696061", help="the former version (a git revision)")
    ap.add_argument("--repeat", type=int, default=5, help="alternating runs of each command (median)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = extract(args.rev, Path(tmp))
        print(f"command start-up, {args.rev} against this tree, medians of {args.repeat} alternating runs; "
              f"load average {os.getloadavg()[0]:.1f}")
        print(f"  {'command':32} {'before [s]':>10} {'after [s]':>10} {'ratio':>7}")
        for label, module, argv in CASES:
            before, after = [], []
            for _ in range(args.repeat):
                before.append(wall(old, module, argv))
                after.append(wall(ROOT, module, argv))
            b, a = statistics.median(before), statistics.median(after)
            print(f"  {label:32} {b:10.3f} {a:10.3f} {b / a:6.1f}x")


if __name__ == "__main__":
    main()
