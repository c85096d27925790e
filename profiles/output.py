"""How every command and table of the toolkit writes numbers: one JSON converter, one cell formatter.

`jsonable` makes any result (dicts, lists, tuples, numpy scalars and arrays) strict JSON:
non-finite floats become ``null``. A measure that is unbounded by construction (the step
profile's jerk) is ``inf`` in Python; in JSON it is ``null``, and the profiles command also lists
such keys under ``unbounded`` (`unbounded_keys`) so that ``null`` is never ambiguous.
`format_value` is the one formatter of table cells (Markdown, terminal, HTML).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def jsonable(value: Any) -> Any:
    """`value` with non-finite floats as None, numpy scalars and arrays as Python numbers and lists."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


def to_json(value: Any, indent: int | None = 2) -> str:
    """Strict JSON text of `value` (`jsonable` first; NaN and inf never appear)."""
    return json.dumps(jsonable(value), indent=indent, allow_nan=False)


def unbounded_keys(values: dict[str, Any]) -> list[str]:
    """Keys of `values` whose value is +-inf (unbounded measures, written as null in JSON)."""
    return [k for k, v in values.items() if isinstance(v, (float, np.floating)) and math.isinf(v)]


def format_value(value: Any, digits: int = 4, spec: str | None = None) -> str:
    """One table cell: '-' for None, yes/no for booleans, inf/nan spelt out, numbers to `digits`
    significant figures (or with the format `spec`, e.g. ``".3f"``)."""
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return format(int(value), spec) if spec else str(int(value))
    if isinstance(value, (float, np.floating)):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        if spec:
            return format(float(value), spec)
        if value == int(value) and abs(value) < 1e6:
            return str(int(value)) if abs(value) >= 1 or value == 0 else f"{value:.{digits}g}"
        return f"{value:.{digits}g}"
    return str(value)


__all__ = ["jsonable", "to_json", "unbounded_keys", "format_value"]
