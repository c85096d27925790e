"""The toolkit's version, one source for all three packages: the installed distribution's metadata
(pyproject.toml's ``version``), or, in a source checkout that was never installed, that file itself."""

from __future__ import annotations

from importlib import metadata
from pathlib import Path

DISTRIBUTION = "convoy-driveability"


def _version() -> str:
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        pyproject = Path(__file__).resolve().parent.parent / "pyproject.toml"
        try:
            for line in pyproject.read_text(encoding="utf-8").splitlines():
                if line.startswith("version"):
                    return line.split("=", 1)[1].strip().strip('"')
        except OSError:
            pass
        return "0+unknown"


__version__ = _version()
