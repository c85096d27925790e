"""What the three command lines share: --version from one source, quiet broken pipes, no files or
chatter unless asked for, and a --help that does not load the numerics."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import evaluation
import platoon
import profiles

BIN = Path(sys.executable).parent
COMMANDS = ("profiles", "platoon", "evaluation")


@pytest.mark.parametrize("command", COMMANDS)
def test_version_from_one_source(command):
    """`--version` of every command and `__version__` of every package are the distribution's."""
    from importlib import metadata

    proc = subprocess.run([str(BIN / command), "--version"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == f"{command} {metadata.version('convoy-driveability')}"
    assert profiles.__version__ == platoon.__version__ == evaluation.__version__ == metadata.version("convoy-driveability")


def test_a_closed_pipe_ends_quietly_with_status_0():
    """`profiles show us06 --json | head -c 100`: the reader leaves early; no error, status 0."""
    proc = subprocess.Popen([str(BIN / "profiles"), "show", "us06", "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.read(10)
    proc.stdout.close()
    assert proc.wait(timeout=120) == 0
    assert proc.stderr.read() == b""


def test_simulate_writes_files_only_with_out_and_keeps_stdout_clean(tmp_path):
    """Without --out nothing is written and stdout is the table; with --out the note goes to stderr."""
    proc = subprocess.run([str(BIN / "platoon"), "simulate", "fig16", "--set", "simulation.dt=0.01", "--no-plot"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 0 and os.listdir(tmp_path) == []
    assert proc.stdout.startswith("# fig16") and "wrote" not in proc.stdout
    out = tmp_path / "sim"
    proc = subprocess.run([str(BIN / "platoon"), "simulate", "fig16", "--set", "simulation.dt=0.01", "--no-plot",
                           "--json", "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and (out / "summary.json").is_file()
    assert proc.stdout.lstrip().startswith("{") and proc.stderr.strip() == f"platoon simulate: wrote {out}/"


HEAVY = ("numpy", "scipy", "matplotlib", "numba", "casadi", "yaml", "pandas", "dask")


@pytest.mark.parametrize("argv", [["profiles", "--help"], ["profiles", "optimise", "--help"], ["platoon", "--help"],
                                  ["platoon", "simulate", "--help"], ["evaluation", "--help"],
                                  ["evaluation", "sweep", "--help"], ["evaluation", "pareto", "--help"]])
def test_help_does_not_load_the_numerics(argv):
    """--help imports none of numpy, scipy, matplotlib, numba, casadi, yaml, pandas or dask (they
    cost seconds on a busy machine); `platoon design --help` is the one exception (its defaults
    come from the model)."""
    command, *rest = argv
    code = (f"import sys\nfrom {command}.cli import main\ntry:\n    main({rest!r})\nexcept SystemExit:\n    pass\n"
            f"print('LOADED', ' '.join(m for m in {HEAVY!r} if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.splitlines()[-1].strip() == "LOADED", proc.stdout[-300:]


class _Stream:
    def __init__(self, tty: bool):
        self.tty, self.text = tty, ""

    def isatty(self) -> bool:
        return self.tty

    def write(self, s: str) -> None:
        self.text += s

    def flush(self) -> None:
        pass


@pytest.mark.parametrize("tty, quiet, verbose, shown", [
    (True, False, False, "progress note"),        # a terminal sees where a long run stands
    (False, False, False, "note"),                # a log or a test capturing stderr does not
    (False, False, True, "progress note detail"),
    (True, True, False, ""),                      # --quiet: errors only
])
def test_one_rule_for_what_goes_to_stderr(tty, quiet, verbose, shown):
    from profiles.cliutil import Reporter

    stream = _Stream(tty)
    say = Reporter("cmd", quiet, verbose, stream)
    say.progress("progress")
    say.note("note")
    say.detail("detail")
    assert stream.text == "".join(f"cmd: {w}\n" for w in shown.split())


def test_design_writes_its_note_on_stderr_not_into_the_summary(tmp_path):
    out = tmp_path / "d"
    proc = subprocess.run([str(BIN / "platoon"), "design", "--n-points", "40", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and (out / "design.json").is_file()
    assert "wrote" not in proc.stdout and proc.stderr == f"platoon design: wrote {out}/" \
        "{region,poles,string_gain,string_set}.png and design.json\n"
