"""Running a sweep: the cases in chunks on Dask distributed (or in this process), rows to Parquet.

Schedulers (``scheduler=``):

* ``None``: the address in ``DASK_SCHEDULER_ADDRESS`` if set, else ``"local"``;
* ``"local"``: a `distributed.LocalCluster` started and closed here, one single-threaded worker
  process per core (``workers=`` to choose), ``PLATOON_THREADS=1`` in each;
* ``"synchronous"`` (or ``"inline"``): every chunk in this process, in order (tests, debugging,
  and small sweeps such as the report's, where starting processes costs more than it saves);
* an address (``tcp://host:8786``): an existing cluster (``dask scheduler`` / ``dask worker``,
  dask-jobqueue, Kubernetes); every worker must have this toolkit installed (checked first).

The driver generates cases lazily and keeps at most ``2 x workers + 2`` chunks in flight, so its
memory is O(chunks in flight) whatever the number of cases; each finished chunk is written as a
Parquet part at once (`evaluation.sweep.store`). Tasks carry chunks, not cases: Dask costs about
3 ms a task. A worker killed mid-task loses that task, which the scheduler runs again elsewhere
(``distributed.scheduler.allowed-failures`` times); a killed driver loses the chunks in flight,
and a rerun into the same folder computes only the chunks without a part.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path
from typing import Any, Callable, Iterator

from .cases import CaseSet, base_config, default_chunk_size, n_chunks
from .spec import SweepError, SweepSpec, load_spec, value_text
from .store import Store, case_table, sort_table, to_pandas
from .worker import Plan, probe, run_chunk, scenario_from_config

#: Largest number of cases run without ``yes=True`` (``--yes``).
MAX_CASES = 10**6
#: Seconds to wait for a scheduler to answer.
CONNECT_TIMEOUT = 10.0
SYNCHRONOUS = ("synchronous", "inline", "sync")
#: Dask settings of the local cluster's workers. A nanny starts its worker with glibc's
#: ``MALLOC_TRIM_THRESHOLD_`` = 64 kB (distributed's default, to hand memory back to the system): then
#: every freed trace array is returned and the next one faults its pages in again, and a case runs
#: about 1.6x slower than in the driver (measured on the tests' two-vehicle case). With the limits
#: raised a worker keeps its working set (a few hundred MB at most) and runs at the driver's speed.
#: For your own cluster set the same (docs: ``DASK_DISTRIBUTED__NANNY__PRE_SPAWN_ENVIRON__...``).
WORKER_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": str(2**28),
                 "distributed.nanny.pre-spawn-environ.MALLOC_MMAP_THRESHOLD_": str(2**26)}
#: Values of each axis whose scenario is checked before the sweep starts (the others lie between).
PROBES_PER_AXIS = 12


class Progress:
    """Cases done, rate and ETA, one line on stderr at most every `every` seconds."""

    def __init__(self, total: int, done: int = 0, say: Callable[[str], None] | None = None, every: float = 1.0):
        self.total, self.done, self.start_done = total, done, done
        self.say = say
        self.every = every
        self.t0 = time.perf_counter()
        self.last = -math.inf
        self.shown = -1

    def add(self, n: int, final: bool = False) -> None:
        self.done += n
        now = time.perf_counter()
        if self.say is None or (not final and now - self.last < self.every) or (final and self.shown == self.done):
            return
        self.shown = self.done
        self.last = now
        run = self.done - self.start_done
        rate = run / max(now - self.t0, 1e-9)
        left = self.total - self.done
        eta = f", ETA {left / rate:.0f} s" if rate > 0 and left else ""
        self.say(f"{self.done:,}/{self.total:,} cases ({100 * self.done / max(self.total, 1):.1f} %), "
                 f"{rate:.1f} cases/s{eta}")


def _digest(spec: SweepSpec, limits: Any) -> str:
    import hashlib

    return hashlib.sha256(f"{spec.digest()}|{limits_digest(limits)}".encode()).hexdigest()[:16]


def limits_digest(limits: Any) -> str:
    """A hash of the scoring limits (they decide the scores of every row)."""
    import hashlib

    return hashlib.sha256(repr(limits.limits).encode()).hexdigest()[:16]


def make_plan(spec: SweepSpec, limits: Any) -> tuple[Plan, CaseSet]:
    """The plan sent to workers and the lazy case set; every axis checked by building the
    scenarios of its probe values (`probe_cases`) before anything runs."""
    cfg, _prov = base_config(spec)
    salt = f"{spec.stability}|{sorted(spec.dspec.items())}|{limits_digest(limits)}"
    plan = Plan(spec=spec, base_cfg=cfg, base_dir=str(Path(spec.base_path).parent), source=spec.source or "sweep",
                limits=limits, salt=salt)
    cases = CaseSet(spec, cfg, salt)
    probe_cases(plan, cases)
    return plan, cases


def probe_cases(plan: Plan, cases: CaseSet) -> None:
    """SweepError naming the axis value whose scenario is invalid: each axis's values (up to
    `PROBES_PER_AXIS`, ends included) with the other axes at the first case's values. Optimised
    leads are checked as the smooth profile over the same distance (solving them is the work)."""
    from platoon.composition import ScenarioError

    spec = plan.spec
    if cases.n == 0:
        raise SweepError(f"{spec.source}: the sweep has no cases")
    first = list(cases.params(0))
    seen: set[str] = set()
    problems: list[str] = []
    for k, axis in enumerate(spec.axes):
        vals = list(axis.values) if not axis.continuous else list(axis.interval)
        if len(vals) > PROBES_PER_AXIS:
            step = (len(vals) - 1) / (PROBES_PER_AXIS - 1)
            vals = [vals[round(j * step)] for j in range(PROBES_PER_AXIS)]
        for v in vals:
            params = list(first)
            params[k] = v
            cfg = cases.config(tuple(params))
            if isinstance(cfg.get("profile"), dict) and cfg["profile"].get("kind") in ("optimal", "convoy-optimal"):
                p = cfg["profile"]
                cfg["profile"] = {"kind": "smooth", "distance": p["distance"], "vmax": p["limits"]["max_speed"]}
            try:
                scenario_from_config(cfg, plan.base_dir, "sweep")
            except ScenarioError as exc:
                for line in exc.problems:
                    msg = line.split(": ", 1)[-1]
                    if msg not in seen:
                        seen.add(msg)
                        problems.append(f"{spec.source}: axes: {axis.key} = {value_text(v)}: {msg}")
    if problems:
        raise SweepError(problems)


# ---------------------------------------------------------------------------------------- engines
class _Inline:
    """Runs each chunk in this process when asked for its result."""

    n_workers = 1

    def run(self, plan: Plan, jobs: Iterator[tuple[int, list]]) -> Iterator[dict]:
        for k, chunk in jobs:
            yield run_chunk(plan, k, chunk)

    def close(self) -> None:
        pass


class _Dask:
    """A distributed Client: on a LocalCluster it starts, or on an existing scheduler."""

    def __init__(self, address: str | None, workers: int | None):
        import logging

        import dask
        from distributed import Client, LocalCluster

        self.cluster = None
        self.client = None
        self._config = None
        try:
            if address is None:
                n = workers or max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                                   else (os.cpu_count() or 1))
                # Kept while the cluster lives (a nanny restarting a killed worker reads it again).
                self._config = dask.config.set(WORKER_CONFIG)
                with dask.config.set({"distributed.worker.daemon": False}):
                    self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                                dashboard_address=":0", silence_logs=logging.ERROR,
                                                env={"PLATOON_THREADS": "1"})
                self.client = Client(self.cluster, timeout=CONNECT_TIMEOUT)
            else:
                try:
                    self.client = Client(address, timeout=CONNECT_TIMEOUT)
                except (OSError, TimeoutError, ValueError) as exc:
                    raise SweepError(f"--scheduler {address}: cannot reach the scheduler within "
                                     f"{CONNECT_TIMEOUT:g} s ({type(exc).__name__}: {' '.join(str(exc).split())[:200]})")
            self._check_workers(address)
        except BaseException:
            self.close()
            raise

    def _check_workers(self, address: str | None) -> None:
        deadline = time.monotonic() + CONNECT_TIMEOUT
        while not self.client.scheduler_info(n_workers=-1).get("workers"):
            if time.monotonic() > deadline:
                raise SweepError(f"--scheduler {address}: no worker joined within {CONNECT_TIMEOUT:g} s")
            time.sleep(0.1)
        # every worker must import the toolkit: the task's function travels by reference
        got = self.client.run(exec, "import evaluation.sweep.worker", on_error="return")
        bad = [w for w, r in got.items() if isinstance(r, BaseException)]
        if bad:
            exc = got[bad[0]]
            raise SweepError(f"--scheduler {address}: worker {bad[0]} cannot import the toolkit "
                             f"({type(exc).__name__}: {exc}); install it on every worker (pip install "
                             "convoy-driveability) in the same version")

    @property
    def n_workers(self) -> int:
        return max(1, len(self.client.scheduler_info(n_workers=-1).get("workers", {})))

    def run(self, plan: Plan, jobs: Iterator[tuple[int, list]]) -> Iterator[dict]:
        from distributed import as_completed

        # the plan travels with each task (a few kB): a scattered copy would die with its worker
        limit = 2 * self.n_workers + 2
        pending = as_completed()
        n_pending = 0
        for k, chunk in jobs:
            pending.add(self.client.submit(run_chunk, plan, k, chunk, pure=False, key=f"sweep-chunk-{k}-"
                                           f"{os.getpid()}-{time.monotonic_ns()}"))
            n_pending += 1
            while n_pending >= limit:
                fut = next(pending)
                n_pending -= 1
                yield fut.result()
                fut.release()
        for fut in pending:
            yield fut.result()
            fut.release()

    def close(self) -> None:
        for obj in (self.client, self.cluster):
            if obj is not None:
                try:
                    obj.close()
                except Exception:  # noqa: BLE001 -- closing after a failure: the first error is the one to report
                    pass
        if self._config is not None:
            self._config.__exit__(None, None, None)
            self._config = None


def _engine(scheduler: str | None, workers: int | None) -> Any:
    if scheduler is None:
        scheduler = os.environ.get("DASK_SCHEDULER_ADDRESS") or "local"
    if scheduler in SYNCHRONOUS:
        return _Inline()
    if scheduler == "local":
        return _Dask(None, workers)
    return _Dask(scheduler, workers)


# ---------------------------------------------------------------------------------------- run
def run(spec: Any, out: str | os.PathLike | None = None, *, overrides: list[str] | tuple[str, ...] = (),
        scheduler: str | None = None, workers: int | None = None, limits: Any = None, max_cases: int = MAX_CASES,
        yes: bool = False, csv: bool = False, progress: Callable[[str], None] | None = None,
        note: Callable[[str], None] | None = None, dry_run: bool = False) -> Any:
    """Run a sweep and return its case table (module notes; `evaluation.sweep.spec` for the file).

    Parameters
    ----------
    spec : path, str, dict or SweepSpec
        A sweep file, a packaged sweep's name, a mapping, or a loaded spec.
    out : path, optional
        Sweep folder (`evaluation.sweep.store`): parts as chunks finish, results.parquet at the
        end; a rerun into it resumes. Without it the rows stay in memory.
    overrides : list of str
        ``key=value`` overrides of the base scenario (``--set``).
    scheduler : str, optional
        ``None`` / ``"local"`` / ``"synchronous"`` / an address (module notes).
    workers : int, optional
        Worker processes of the local cluster (default: one per core).
    limits : evaluation.scoring.Limits, optional
        Scoring limits (default the packaged ones).
    max_cases : int
        Refuse more cases than this unless ``yes``.
    csv : bool
        Also write results.csv.
    progress : callable, optional
        Receives progress lines (cases done, rate, ETA).
    note : callable, optional
        Receives what the user should know about the run: on a resume, how many cases an earlier
        run finished (`evaluation sweep` shows it unless ``--quiet``).
    dry_run : bool
        Generate every case and its id without simulating; returns a DataFrame of ids and
        parameters (``out`` not written).

    Returns
    -------
    pandas.DataFrame
        One row per case, sorted by ``case_id`` (then ``case_index``); columns `store.case_schema`.

    Raises
    ------
    SweepError
        Bad spec, unknown axis key, empty axis, too many cases, an unreachable scheduler or a
        worker without the toolkit: one line each, before anything is written.
    """
    from ..scoring import default_limits

    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec, overrides)
    elif overrides:
        raise SweepError("overrides: give them to load_spec with the spec, not to run with a loaded spec")
    limits = limits or default_limits()
    n = spec.n_cases()
    if n > max_cases and not yes:
        raise SweepError(f"{spec.source}: {n:,} cases, more than --max-cases {max_cases:,}; pass --yes (or "
                         "yes=True) to run them, or raise --max-cases")
    plan, cases = make_plan(spec, limits)
    size = spec.chunk_size or default_chunk_size(n)
    if dry_run:
        return _dry_run(spec, cases, size, progress)
    store = None
    done: set[int] = set()
    if out is not None:
        store = Store(out, spec, _digest(spec, limits), size, n)
        size = store.check()
        done = store.done()
    total_chunks = n_chunks(n, size)
    # nothing left to compute (a finished sweep rerun): no cluster to start
    engine = _engine(scheduler, workers) if len(done) < total_chunks else _Inline()
    bar = Progress(n, sum(len(r) for k, r in cases.chunks(size) if k in done) if done else 0, progress)
    if done and note is not None:
        note(f"resuming in {out}: {bar.done:,} of {n:,} cases already done ({len(done):,} of "
             f"{total_chunks:,} chunks)")
    rows: list[dict] = []
    try:
        if store is not None:
            from .plot import design_context

            store.open({"design": design_context(spec).as_dict()})

        def jobs() -> Iterator[tuple[int, list]]:
            for k, idx in cases.chunks(size):
                if k not in done:
                    yield k, [cases.case(i) for i in idx]

        for result in engine.run(plan, jobs()):
            if store is not None:
                store.write(result)
            else:
                rows += result["cases"]
            bar.add(len(result["cases"]))
    finally:
        engine.close()
    bar.add(0, final=True)
    if store is not None:
        return store.merge(total_chunks, csv=csv)
    return to_pandas(sort_table(case_table(spec, rows)))


def _dry_run(spec: SweepSpec, cases: CaseSet, size: int, progress: Callable[[str], None] | None) -> Any:
    """Ids and parameters of every case, generated chunk by chunk (memory: the result's rows)."""
    bar = Progress(cases.n, 0, progress)
    rows = []
    for _k, idx in cases.chunks(size):
        for i in idx:
            c = cases.case(i)
            rows.append({"case_id": c.case_id, "case_index": c.index, **dict(zip(spec.keys, c.params))})
        bar.add(len(idx))
    bar.add(0, final=True)
    return to_pandas(sort_table(case_table(spec, rows)).select(["case_id", "case_index", *spec.keys]))


def count_ids(spec: Any, overrides: tuple[str, ...] = (), limits: Any = None) -> tuple[int, str]:
    """(number of cases, hash of every case id in order) without keeping them: the generation
    pass of a dry run in O(1) memory (the benchmark's driver-memory figure)."""
    import hashlib

    from ..scoring import default_limits

    if not isinstance(spec, SweepSpec):
        spec = load_spec(spec, overrides)
    plan, cases = make_plan(spec, limits or default_limits())
    h = hashlib.sha256()
    size = spec.chunk_size or default_chunk_size(cases.n)
    for _k, idx in cases.chunks(size):
        for i in idx:
            h.update(cases.case(i).case_id.encode())
    return cases.n, h.hexdigest()[:16]


def stderr_progress(prefix: str = "evaluation sweep") -> Callable[[str], None]:
    return lambda msg: print(f"{prefix}: {msg}", file=sys.stderr, flush=True)


__all__ = ["run", "make_plan", "probe_cases", "count_ids", "Progress", "MAX_CASES", "CONNECT_TIMEOUT", "SYNCHRONOUS",
           "probe", "stderr_progress"]
