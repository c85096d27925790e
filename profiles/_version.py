"""The toolkit's version, one source for all three packages and for the distribution.

pyproject.toml reads it from here (``[tool.setuptools.dynamic]``), so an installed toolkit and a
source checkout report the same string, and no command pays for `importlib.metadata` to learn it.
"""

__version__ = "0.1.0"
