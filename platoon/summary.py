"""The summary of one simulated scenario as a document: what ``platoon simulate`` prints and writes.

`summary_document` gathers the scenario's settings, the lead profile's headline numbers and the
per-vehicle summaries of `platoon.response` into one JSON-ready mapping (keys with units, the
docs/vocabulary.md); `summary_markdown` renders it as the Markdown table the command
prints. Both are plain functions, so a notebook gets exactly what the command line shows.
"""

from __future__ import annotations

from typing import Any

from profiles.output import format_value, jsonable

from .response import ConvoyResponse
from .scenario import Scenario


def summary_document(scenario: Scenario, response: ConvoyResponse) -> dict[str, Any]:
    """The summary object of ``platoon simulate --json`` and summary.json (units in the keys; no NaN or inf)."""
    lead = scenario.profile
    ctl = [{"kp_1ps2": c.kp, "kd_1ps": c.kd, "headway_s": c.headway, "feedforward": c.feedforward}
           for c in scenario.platoon.controllers]
    doc = {
        "scenario": scenario.name,
        "source": scenario.source,
        "description": scenario.description,
        "dt_s": scenario.dt,
        "duration_s": scenario.duration,
        "n_vehicles": scenario.platoon.n,
        "lead_mode": scenario.platoon.lead,
        "controller": ctl[0] if all(c == ctl[0] for c in ctl) else ctl,
        "lead_profile": {"name": lead.name, "travel_time_s": lead.travel_time, "distance_m": lead.distance,
                         "peak_speed_mps": lead.peak_speed, "peak_accel_mps2": lead.peak_accel,
                         "peak_decel_mps2": lead.peak_decel},
        "string_amplification": response.string_amplification,
        "collided": bool(response.collided.any()),
        "diverged": bool(response.diverged.any()),
        "reversed": bool(response.reversed.any()),
        "vehicles": response.summary(),
    }
    return jsonable(doc)


_TABLE = (("vehicle", "vehicle", "d"), ("peak accel [m/s^2]", "peak_accel_mps2", ".3f"),
          ("peak decel [m/s^2]", "peak_decel_mps2", ".3f"), ("peak jerk [m/s^3]", "peak_jerk_mps3", ".3f"),
          ("peak jerk [m/s^2 per ms]", "peak_jerk_mps2_per_ms", ".3e"), ("min speed [m/s]", "min_speed_mps", ".3f"),
          ("min gap [m]", "min_gap_m", ".3f"), ("arrival [s]", "arrival_time_s", ".3f"), ("flags", None, ""))


def _flags(row: dict[str, Any]) -> str:
    """Collided, diverged (with the time) and reversed, as far as set."""
    flags = ["collided"] if row["collided"] else []
    if row["diverged"]:
        flags.append(f"diverged at {row['diverged_at_s']:g} s")
    if row["reversed"]:
        flags.append("reversed")
    return ", ".join(flags)


def summary_markdown(doc: dict[str, Any]) -> str:
    """The summary document as a Markdown table (what ``platoon simulate`` prints and writes as summary.md)."""
    amp = format_value(doc["string_amplification"], spec=".3f")
    lines = [f"# {doc['scenario']}", "", doc["description"] or "", "",
             f"dt = {doc['dt_s']:g} s, duration = {doc['duration_s']:g} s, lead: {doc['lead_mode']}, "
             f"string amplification of peak acceleration (last / first) = {amp}", "",
             "| " + " | ".join(h for h, _, _ in _TABLE) + " |",
             "|" + "|".join("---:" for _ in _TABLE) + "|"]
    for row in doc["vehicles"]:
        lines.append("| " + " | ".join(_flags(row) if k is None else format_value(row[k], spec=spec or None)
                                       for _, k, spec in _TABLE) + " |")
    return "\n".join(lines) + "\n"


__all__ = ["summary_document", "summary_markdown"]
