"""Design-space sweeps: many convoy cases from one base scenario, on Dask from a laptop to a cluster.

``evaluation.sweep.run(spec, out=...)`` runs every case of a sweep specification (a YAML file,
`evaluation.sweep.spec`) and returns one row per case as a pandas DataFrame; the command is
``evaluation sweep SPEC``. Modules by concept:

`spec`     the sweep file: base scenario, axes, combination mode, strict checks (`SweepError`)
`cases`    lazy case generation, each case's resolved scenario and its stable id
`worker`   one chunk of cases on a worker: simulate, score, design measures; rows out
`store`    Parquet parts written atomically as chunks finish, the merged results, resume
`engine`   the schedulers (in-process, LocalCluster, an existing cluster), progress, `run`
`plot`     heat maps over two axes faceted by a third, and the gain plane (the paper's Fig. 12)
`cli`      the ``evaluation sweep`` subcommand's actions
"""

from __future__ import annotations

from profiles._lazy import lazy_names

# Loaded on first use: `evaluation --help` builds this subcommand's parser without numpy or dask.
_LAZY = {"SweepError": "spec", "SweepSpec": "spec", "load_spec": "spec", "packaged_sweeps": "spec",
         "MAX_CASES": "engine", "run": "engine", "read_results": "store"}


__getattr__, __dir__ = lazy_names(__name__, _LAZY)

__all__ = ["run", "load_spec", "SweepSpec", "SweepError", "packaged_sweeps", "MAX_CASES", "read_results"]
