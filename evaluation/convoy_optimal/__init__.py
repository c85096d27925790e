"""Convoy-aware lead profile: minimise the followers' jerk, not the lead's.

Why
---
The lead-only optimum of `profiles.optimal` minimises the comfort of the *desired* lead motion.
Behind the paper's new gains (h = 0.6 s) the convoy amplifies sustained low-frequency jerk by
about 12 % per vehicle, so a lead profile with a low but long jerk plateau ends up with a higher
worst-vehicle peak jerk than the paper's cubic "smooth" profile (see `evaluation.pareto`). This
module optimises the lead profile for the convoy behind it, at one travel time
(`convoy_optimal_profile`) or along a front of travel times (`convoy_optimal_front`).

Modules
-------
`evaluation.convoy_optimal.follower_map`
    The follower-jerk map: each follower's jerk is a Toeplitz matrix times the lead's
    piecewise-constant jerk (why the problem is linear; the transcription).
`evaluation.convoy_optimal.optimum`
    The QP at one travel time, its constraint generation, verification and jerk-cap statement
    (`convoy_optimal_profile`).
`evaluation.convoy_optimal.front`
    The front over travel times, warm started, each lead verified by a 1 ms simulation
    (`convoy_optimal_front`).

The names below are importable from here.
"""

from __future__ import annotations

from .front import SIMULATION_TOL, ConvoyFrontPoint, convoy_optimal_front, verify_by_simulation
from .follower_map import (DEFAULT_MESH_STEP, DEFAULT_SAMPLES_PER_STEP, DEFAULT_TAIL, JerkMap, convoy_kernel, jerk_map,
                       node_matrices, pulse_profile, speed_matrix, toeplitz_rows)
from .optimum import (CAP_MULTIPLIER_TOL, COMPLEMENTARITY_TOL, DEFAULT_W_ENERGY, DEFAULT_W_SMOOTH, DUAL_TOL,
                      PRIMAL_TOL, ROW_TOL, KKTResiduals, cap_note, convoy_optimal_profile, verify_kkt)

__all__ = ["convoy_kernel", "convoy_optimal_profile", "convoy_optimal_front", "ConvoyFrontPoint", "JerkMap",
           "jerk_map", "pulse_profile", "node_matrices", "speed_matrix", "toeplitz_rows", "verify_kkt",
           "KKTResiduals", "verify_by_simulation", "cap_note", "DEFAULT_MESH_STEP", "DEFAULT_SAMPLES_PER_STEP",
           "DEFAULT_TAIL", "DEFAULT_W_SMOOTH", "DEFAULT_W_ENERGY", "ROW_TOL", "PRIMAL_TOL", "DUAL_TOL",
           "COMPLEMENTARITY_TOL", "CAP_MULTIPLIER_TOL", "SIMULATION_TOL"]
