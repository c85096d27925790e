"""Where a sweep's rows live: Parquet parts written atomically as chunks finish, merged at the end.

Layout of a sweep folder::

    OUT/sweep.json                what was swept (spec digest, chunking, cases) -- resumes check it
    OUT/parts/part-0000042.parquet            rows of chunk 42, one per case
    OUT/parts/part-0000042.vehicles.parquet   one per case and vehicle (per_vehicle: true)
    OUT/results.parquet           every case, sorted by case id (then index)
    OUT/results.csv               the same, on request
    OUT/vehicles.parquet          per-vehicle rows (per_vehicle: true)

A part is written to a temporary file and renamed (`profiles.fileio.atomic_write`), the vehicle
part before the case part, so a chunk is done exactly when its case part exists: a run killed at
any moment leaves whole parts and loses only the chunks in flight, and a rerun skips the chunks
whose parts exist. Columns and types are fixed by the spec (`case_schema`), not by the values, so
every part and every run gives the same table.
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path
from typing import Any, Iterable

from profiles.fileio import atomic_write, atomic_write_text, remove_stale_temporaries

from .spec import SweepError, SweepSpec
from .worker import BOOL_KEYS, MEASURE_KEYS, STRING_KEYS

MANIFEST = "sweep.json"
PARTS = "parts"
RESULTS = "results.parquet"
VEHICLES = "vehicles.parquet"
#: Per-vehicle keys that are flags or counts (the others are floats).
_VEHICLE_BOOLS = ("reversed", "collided", "diverged")
_VEHICLE_INTS = ("vehicle",)


def case_schema(spec: SweepSpec) -> Any:
    """The Arrow schema of the case rows: ``case_id``, ``case_index``, the axes, `MEASURE_KEYS`."""
    import pyarrow as pa

    types = {"float64": pa.float64(), "int64": pa.int64(), "bool": pa.bool_(), "string": pa.string()}
    fields = [pa.field("case_id", pa.string()), pa.field("case_index", pa.int64())]
    fields += [pa.field(a.key, types[a.dtype()]) for a in spec.axes]
    for k in MEASURE_KEYS:
        fields.append(pa.field(k, pa.bool_() if k in BOOL_KEYS else pa.string() if k in STRING_KEYS else pa.float64()))
    return pa.schema(fields)


def vehicle_schema(rows: list[dict]) -> Any:
    """Schema of per-vehicle rows from their keys (flags bool, vehicle int64, the rest float64)."""
    import pyarrow as pa

    keys = list(dict.fromkeys(k for r in rows for k in r))
    return pa.schema([pa.field(k, pa.string() if k == "case_id" else pa.bool_() if k in _VEHICLE_BOOLS
                               else pa.int64() if k in _VEHICLE_INTS else pa.float64()) for k in keys])


def _axis_value(spec: SweepSpec, key: str, v: Any) -> Any:
    a = next(a for a in spec.axes if a.key == key)
    if a.dtype() == "string" and not isinstance(v, str):
        return json.dumps(v)
    if a.dtype() == "float64" and v is not None:
        return float(v)
    return v


def case_table(spec: SweepSpec, rows: list[dict]) -> Any:
    """An Arrow table of case rows under `case_schema`."""
    import pyarrow as pa

    keys = set(spec.keys)
    norm = [{k: (_axis_value(spec, k, v) if k in keys else v) for k, v in r.items()} for r in rows]
    return pa.Table.from_pylist(norm, schema=case_schema(spec))


def _parquet_bytes(table: Any) -> bytes:
    import pyarrow.parquet as pq

    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd")
    return buf.getvalue()


def write_parquet(path: str | os.PathLike, table: Any) -> None:
    """Write an Arrow table as Parquet, atomically."""
    data = _parquet_bytes(table)
    atomic_write(path, lambda fh: fh.write(data))


class Store:
    """A sweep folder (module notes).

    Parameters
    ----------
    out : path
    spec : SweepSpec
    digest : str
        What decides the rows (`SweepSpec.digest` with the limits and salt): a folder holding
        another sweep is refused, not mixed.
    chunk_size : int
    n_cases : int
    """

    def __init__(self, out: str | os.PathLike, spec: SweepSpec, digest: str, chunk_size: int, n_cases: int):
        self.out = Path(out)
        self.spec = spec
        self.digest = digest
        self.chunk_size = chunk_size
        self.n_cases = n_cases

    @property
    def parts(self) -> Path:
        return self.out / PARTS

    def check(self) -> int:
        """The chunk size to use: the folder's own when it holds this sweep (a resume); SweepError
        when it holds another one or is not a sweep folder. Writes nothing."""
        if self.out.exists() and not self.out.is_dir():
            raise SweepError(f"--out {self.out}: exists and is not a folder")
        man = self.out / MANIFEST
        if man.is_file():
            try:
                doc = json.loads(man.read_text())
            except (OSError, ValueError) as exc:
                raise SweepError(f"--out {self.out}: {MANIFEST} unreadable ({exc}); remove the folder or choose "
                                 "another --out") from None
            if doc.get("digest") != self.digest:
                raise SweepError(f"--out {self.out}: holds the results of another sweep (digest {doc.get('digest')}, "
                                 f"this one {self.digest}); choose another --out or remove it")
            self.chunk_size = int(doc["chunk_size"])
        elif self.out.is_dir() and any(self.out.iterdir()):
            raise SweepError(f"--out {self.out}: not empty and not a sweep folder (no {MANIFEST}); choose another --out")
        return self.chunk_size

    def open(self, extra: dict | None = None) -> None:
        """Create the folder and its manifest (kept as it is on a resume); `extra` adds keys. On a
        resume, the temporary files of writers killed mid-write are removed (those older than
        `profiles.fileio.STALE_SECONDS`: a fresh one may be another driver's, writing now)."""
        self.parts.mkdir(parents=True, exist_ok=True)
        for folder in (self.out, self.parts):
            remove_stale_temporaries(folder)
        man = self.out / MANIFEST
        if not man.is_file():
            import evaluation

            atomic_write_text(man, json.dumps({
                "digest": self.digest, "chunk_size": self.chunk_size, "n_cases": self.n_cases,
                "base": self.spec.base, "axes": list(self.spec.keys), "mode": self.spec.mode,
                "version": getattr(evaluation, "__version__", "?"), **(extra or {})}, indent=1) + "\n")

    def part(self, chunk: int, vehicles: bool = False) -> Path:
        return self.parts / f"part-{chunk:07d}{'.vehicles' if vehicles else ''}.parquet"

    def done(self) -> set[int]:
        """Chunks whose case part exists (O(chunks) memory)."""
        if not self.parts.is_dir():
            return set()
        out = set()
        for name in os.listdir(self.parts):
            if name.startswith("part-") and name.endswith(".parquet") and ".vehicles" not in name:
                try:
                    out.add(int(name[5:-8]))
                except ValueError:
                    pass
        return out

    def write(self, result: dict) -> None:
        """Write one finished chunk (`worker.run_chunk`'s result): vehicle part first, case part last."""
        import pyarrow as pa

        k = int(result["chunk"])
        if self.spec.per_vehicle:
            vrows = result["vehicles"]
            table = pa.Table.from_pylist(vrows, schema=vehicle_schema(vrows)) if vrows else pa.table({})
            write_parquet(self.part(k, True), table)
        write_parquet(self.part(k), case_table(self.spec, result["cases"]))

    def merge(self, n_chunks: int, csv: bool = False) -> Any:
        """Concatenate every part of chunks 0..n_chunks-1 into results.parquet (and vehicles.parquet,
        results.csv), sorted by case id then index; returns the case table as a pandas DataFrame."""
        import pyarrow.parquet as pq

        tables = [pq.read_table(self.part(k)) for k in range(n_chunks)]
        table = sort_table(concat(tables, case_schema(self.spec)))
        write_parquet(self.out / RESULTS, table)
        if self.spec.per_vehicle:
            vt = [pq.read_table(self.part(k, True)) for k in range(n_chunks)]
            vt = [t for t in vt if t.num_rows]
            if vt:
                import pyarrow as pa

                v = pa.concat_tables(vt, promote_options="default")
                v = v.sort_by([("case_id", "ascending"), ("vehicle", "ascending")])
                write_parquet(self.out / VEHICLES, v)
        df = to_pandas(table)
        if csv:
            atomic_write_text(self.out / "results.csv", df.to_csv(index=False, float_format=None, lineterminator="\n"))
        return df


def concat(tables: Iterable[Any], schema: Any) -> Any:
    import pyarrow as pa

    tables = list(tables)
    return pa.concat_tables(tables) if tables else schema.empty_table()


def sort_table(table: Any) -> Any:
    """Rows by case id, then case index (a duplicated case keeps its generation order)."""
    return table.sort_by([("case_id", "ascending"), ("case_index", "ascending")])


def to_pandas(table: Any) -> Any:
    """The table as a DataFrame with nullable dtypes that keep None apart from NaN
    (``Float64``, ``Int64``, ``boolean``, ``string``), the same whatever the values."""
    import pandas as pd
    import pyarrow as pa

    types = {pa.float64(): pd.Float64Dtype(), pa.int64(): pd.Int64Dtype(), pa.bool_(): pd.BooleanDtype(),
             pa.string(): pd.StringDtype()}
    return table.to_pandas(types_mapper=types.get)


def read_results(path: str | os.PathLike) -> Any:
    """A results.parquet (or a part) as `to_pandas` gives it: the dtypes of `evaluation.sweep.run`."""
    import pyarrow.parquet as pq

    return to_pandas(pq.read_table(path))


__all__ = ["read_results", "Store", "case_schema", "case_table", "write_parquet", "sort_table", "to_pandas", "MANIFEST", "RESULTS"]
