"""The convoy-aware Pareto front: convoy-optimal leads over travel times, each verified by simulation.

`convoy_optimal_front` builds the follower-jerk map once (`evaluation.convoy_optimal.follower_map`)
for the longest travel time, solves the QP of `evaluation.convoy_optimal.optimum` at each travel
time in increasing order, warm started with the rows that bound the previous optimum, carried to
the new time by stretching it (`_shift_active`), and drives every lead through a full 1 ms
simulation of the convoy (`verify_by_simulation`), which must reproduce the map's follower jerk.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from profiles import VelocityProfile
from profiles.errors import InfeasibleProfileError
from profiles.limits import ProfileLimits
from profiles.qp import OptimisationError

from ..errors import EvaluationError
from .follower_map import DEFAULT_MESH_STEP, DEFAULT_SAMPLES_PER_STEP, DEFAULT_TAIL, JerkMap, jerk_map
from .optimum import (DEFAULT_W_ENERGY, DEFAULT_W_SMOOTH, _check_options, _mesh_intervals, _Problem, _profile,
                      _Solved, _solve_verified)

@dataclass(frozen=True)
class ConvoyFrontPoint:
    """One convoy-optimal lead of a front, verified by a full simulation of the convoy.

    ``worst_peak_jerk_mps3`` and ``worst_vdv_mps175`` are the simulated worst follower's
    (`platoon.simulate` on the dt grid, `profiles.comfort.peak_jerk` and `profiles.comfort.vdv`
    with its 1-32 Hz band weighting); ``qp_worst_peak_jerk_mps3`` the QP's predicted (sampled)
    peak, a lower bound of the simulated one.
    """

    travel_time_s: float
    profile: VelocityProfile
    qp_worst_peak_jerk_mps3: float
    worst_peak_jerk_mps3: float
    worst_vdv_mps175: float
    worst_vehicle: int
    lead_jerk_cap_active: bool
    response: Any = field(default=None, repr=False, compare=False)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready record (keys with units)."""
        m = self.profile.meta
        return {"travel_time_s": self.travel_time_s, "qp_worst_peak_jerk_mps3": self.qp_worst_peak_jerk_mps3,
                "worst_peak_jerk_mps3": self.worst_peak_jerk_mps3, "worst_vdv_mps175": self.worst_vdv_mps175,
                "worst_vehicle": self.worst_vehicle, "lead_peak_jerk_mps3": self.profile.peak_jerk,
                "lead_jerk_cap_mps3": m["lead_jerk_cap_mps3"], "lead_jerk_cap_active": self.lead_jerk_cap_active,
                "lead_jerk_cap_intervals": m["lead_jerk_cap_intervals"], "rounds": m["rounds"],
                "active_samples": m["active_samples"]}


#: Relative agreement demanded between the simulated follower jerk at the QP's samples and H J.
SIMULATION_TOL = 1e-6


def verify_by_simulation(profile: VelocityProfile, platoon: Any, jm: JerkMap, tail: float) -> tuple[Any, float]:
    """Drive `profile` through `platoon` (1 ms simulation) and check the QP's follower-jerk map on it.

    Returns the response and the largest |simulated jerk - H J| at the QP's samples relative to
    the peak [-]; raises `OptimisationError` when it exceeds `SIMULATION_TOL` (the map would not
    describe this convoy).
    """
    import platoon as pl
    from platoon.simulate import default_duration

    N = profile.meta["mesh_intervals"]
    # the default horizon (what `evaluation.pareto` simulates), unless shorter than the QP's
    duration = max(default_duration(profile, platoon), N * jm.mesh_step + tail)
    resp = pl.simulate(profile, platoon, dt=jm.dt, duration=duration)
    k_step = int(round(jm.mesh_step / jm.dt))
    J = profile.j[:N * k_step:k_step]
    H = jm.matrix(N, tail).reshape(jm.vehicles, -1, N)
    pred = H @ J
    # the jerk (a[k+1] - a[k]) / dt (`ConvoyResponse.j`) at the QP's samples only
    a = np.asarray(resp.a, dtype=float)
    idx = np.arange(0, a.shape[1] - 1, k_step // jm.samples_per_step)[:pred.shape[1]]
    sim = (a[:, idx + 1] - a[:, idx]) / jm.dt
    m = min(sim.shape[1], pred.shape[1])
    err = float(np.max(np.abs(sim[:, :m] - pred[:, :m]))) / max(float(np.max(np.abs(pred))), 1e-12)
    if not err <= SIMULATION_TOL:
        raise OptimisationError(f"convoy-optimal lead at travel time {N * jm.mesh_step:g} s: the simulated follower "
                                f"jerk differs from the QP's map by {err:.3g} (relative) > {SIMULATION_TOL:g}",
                                "simulation mismatch")
    return resp, err


def convoy_optimal_front(distance: float, limits: ProfileLimits, platoon: Any, times: Sequence[float], *,
                         dt: float = 1e-3, mesh_step: float = DEFAULT_MESH_STEP,
                         samples_per_step: int = DEFAULT_SAMPLES_PER_STEP, tail: float = DEFAULT_TAIL,
                         w_smooth: float = DEFAULT_W_SMOOTH, w_energy: float = DEFAULT_W_ENERGY,
                         speed_points: int = 2, skip_infeasible: bool = True,
                         progress: Callable[[str], None] | None = None) -> list[ConvoyFrontPoint]:
    """Convoy-optimal leads at several travel times, each verified by a full simulation.

    The follower-jerk map is built once for the longest time; the QPs are solved in increasing T,
    each warm started with the follower samples active at the previous one (module notes).

    Parameters
    ----------
    distance, limits, platoon, dt, mesh_step, samples_per_step, tail, w_smooth, w_energy, speed_points
        As `convoy_optimal_profile`.
    times : sequence of float [s]
        Travel times (each rounded down to a whole number of mesh steps; duplicates after the
        rounding are solved once).
    skip_infeasible : bool
        Leave out travel times too short for the limits (default) instead of raising.
    progress : callable, optional
        Called with one line per point.

    Returns
    -------
    list of ConvoyFrontPoint in increasing travel time: the profile (meta as
    `convoy_optimal_profile`), the QP's predicted and the simulated worst follower's peak jerk
    [m/s^3], the simulated worst VDV [m/s^1.75], whether the lead's jerk cap binds.
    """
    from profiles import comfort

    D, k_step, q = _check_options(distance, limits, dt, mesh_step, samples_per_step, speed_points, w_smooth,
                                  w_energy, tail)
    h = k_step * dt
    try:
        seq = list(times)
    except TypeError:
        raise EvaluationError(f"times: must be a sequence of travel times [s], got {times!r}") from None
    if not seq:
        raise EvaluationError("times: must hold at least one travel time [s]")
    Ns = sorted({_mesh_intervals(t, h) for t in seq})
    say = progress or (lambda _msg: None)
    t0 = time.perf_counter()
    jm = jerk_map(platoon, Ns[-1] * h, dt=dt, mesh_step=h, samples_per_step=q, tail=tail)
    build_s = time.perf_counter() - t0
    out: list[ConvoyFrontPoint] = []
    warm: np.ndarray | None = None
    prev_N = 0
    for k, N in enumerate(Ns, 1):
        if warm is not None:
            warm = _shift_active(warm, jm, prev_N, N, float(tail), (N - 1) + (speed_points * N - 1))
        try:
            pb, solved = _solve_verified(jm, N, D, limits, float(tail), w_smooth, w_energy, speed_points, warm)
        except InfeasibleProfileError:
            if not skip_infeasible:
                raise
            say(f"[{k}/{len(Ns)}] T = {N * h:g} s: infeasible under these limits, left out")
            continue
        prof = _profile(jm, pb, solved, D, limits, k_step, float(tail), w_smooth, w_energy,
                        f"convoy-optimal T={N * h:.2f} s", build_s if not out else 0.0)
        warm, prev_N = _binding(pb, solved), N
        resp, _ = verify_by_simulation(prof, platoon, jm, float(tail))
        pj = [comfort.peak_jerk(resp.a[i], dt) for i in range(resp.a.shape[0])]
        vd = [comfort.vdv(resp.a[i], dt) for i in range(resp.a.shape[0])]
        worst = int(np.argmax(pj))
        pt = ConvoyFrontPoint(N * h, prof, prof.meta["qp_worst_peak_jerk_mps3"], float(pj[worst]), float(max(vd)),
                              worst + 1, bool(prof.meta["lead_jerk_cap_active"]), resp)
        say(f"[{k}/{len(Ns)}] T = {N * h:g} s: worst follower peak jerk {pt.worst_peak_jerk_mps3:.4f} m/s^3 "
            f"(QP {pt.qp_worst_peak_jerk_mps3:.4f}), VDV {pt.worst_vdv_mps175:.5f} m/s^1.75"
            + ("; jerk cap binds" if pt.lead_jerk_cap_active else ""))
        out.append(pt)
    return out


#: Relative closeness to the bound s at which a follower sample counts as binding (warm start),
#: and the neighbours on each side carried with it [samples] (the peaks move as T changes).
_BINDING_REL = 3e-3
_BINDING_DILATE = 2


def _binding(pb: _Problem, solved: _Solved) -> np.ndarray:
    """The follower rows (each side) near the bound s at the optimum, with their neighbours, and
    the lead rows near theirs: the warm start of the next travel time, shape (nF,), (2, vehicles, rows)."""
    z = solved.z
    s = z[pb.N]
    y = (pb.H @ z[:pb.N]).reshape(pb.vehicles, -1)
    near = np.stack([y >= s * (1 - _BINDING_REL), -y >= s * (1 - _BINDING_REL)])
    out = near.copy()
    for d in range(1, _BINDING_DILATE + 1):
        out[..., d:] |= near[..., :-d]
        out[..., :-d] |= near[..., d:]
    GF = pb.F @ z
    lead = (GF >= pb.hi[:pb.nF] - _BINDING_REL) | (GF <= pb.lo[:pb.nF] + _BINDING_REL)
    return lead, out


def _shift_active(warm: tuple[np.ndarray, np.ndarray], jm: JerkMap, n_old: int, n_new: int, tail: float,
                  nF_new: int) -> np.ndarray:
    """Carry the warm rows of `_binding` from N_old to N_new mesh steps, as a catalogue mask.

    A motion over a longer time is, to first order, the old one stretched in time: a row at time
    t <= T_old moves to t T_new / T_old, a row in the tail after the stop moves with the stop.
    """
    lead_old, fol = warm
    r_new = jm.rows(n_new, tail)
    q = jm.samples_per_step

    def carry(k: np.ndarray, end_old: int, end_new: int, size: int) -> np.ndarray:
        k = np.where(k <= end_old, np.rint(k * (end_new / end_old)).astype(int), k + (end_new - end_old))
        return k[(k >= 0) & (k < size)]

    out = np.zeros((2, jm.vehicles, r_new), dtype=bool)
    side, veh, k = np.nonzero(fol)
    k = np.where(k <= n_old * q, np.rint(k * (n_new / n_old)).astype(int), k + (n_new - n_old) * q)
    keep = (k >= 0) & (k < r_new)
    out[side[keep], veh[keep], k[keep]] = True
    lead = np.zeros(nF_new, dtype=bool)
    # the lead rows: a at nodes 1..N-1, then v at speed points 1..(points N - 1), both in time order
    pts = (lead_old.size - (n_old - 1)) // n_old
    lead[carry(np.flatnonzero(lead_old[:n_old - 1]), n_old - 1, n_new - 1, n_new - 1)] = True
    lead[n_new - 1 + carry(np.flatnonzero(lead_old[n_old - 1:]), pts * n_old - 1, pts * n_new - 1,
                           pts * n_new - 1)] = True
    return np.concatenate([lead, out.reshape(-1)])


__all__ = ["convoy_optimal_front", "ConvoyFrontPoint", "verify_by_simulation", "SIMULATION_TOL"]
