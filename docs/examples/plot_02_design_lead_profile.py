"""
Design a lead profile for your own convoy
=========================================

A lead profile that is comfortable for the lead is not necessarily comfortable for the convoy:
a convoy that is not string stable amplifies the lead's sustained jerk from vehicle to vehicle.
This example builds a convoy of its own (eight vehicles, the paper's new gains at a 0.8 s
headway), fixes a trip (400 m between two stops, 50 km/h), and compares three lead profiles of
the same travel time for what the *worst follower* feels:

* the paper's smooth (cubic) profile, ``profiles.cubic``;
* the lead-only optimum, ``profiles.optimal.solve_profile``: least integral of j^2 for the lead;
* the convoy-aware optimum, ``evaluation.convoy_optimal.convoy_optimal_profile``: least peak jerk
  of the worst follower (a QP over the lead's piecewise-constant jerk, checked by simulation).
"""

# %%
# The convoy and the trip
# -----------------------
import numpy as np

import platoon
import profiles
from evaluation.compare import VehicleMeasurer, convoy_summary, evaluate
from evaluation.convoy_optimal import convoy_optimal_profile
from profiles.optimal import solve_profile

convoy = platoon.Platoon.uniform(8, controller=platoon.Controller.new(headway=0.8))   # h [s]
distance, vmax = 400.0, 13.9                                   # [m], [m/s] (50 km/h)
limits = profiles.ProfileLimits(max_speed=vmax, max_accel=2.0, max_decel=2.0, max_jerk=1.0)  # [m/s^2], [m/s^3]

# A like-for-like comparison needs one travel time: take the smooth profile's (its peak
# acceleration 1.5 m/s^2 keeps it inside the limits) and give the optimisers the same.
smooth = profiles.cubic(distance, vmax, peak_accel=1.5)
T = smooth.travel_time
print(f"trip: {distance:g} m under {vmax} m/s; minimum time under the limits "
      f"{profiles.minimum_time(distance, limits):.2f} s; all three profiles take {T:.2f} s")

# %%
# Three lead profiles of the same travel time
# -------------------------------------------
# The optimised profiles come back on the 1 ms grid the convoy is simulated on.
lead_only = solve_profile(distance, limits, "jerk", T)
convoy_opt = convoy_optimal_profile(distance, limits, convoy, T)
leads = {"smooth (cubic)": smooth, "lead-only optimum": lead_only, "convoy-aware optimum": convoy_opt}

# %%
# What the followers feel
# -----------------------
# ``store=False`` keeps no trajectories (we do not plot the followers); ``VehicleMeasurer``
# measures each vehicle as the simulator finishes it, so ``evaluate`` has its rows anyway. VDV
# (eq. 4, 1-32 Hz band) needs at least 320 samples per second: the 1 ms grid has 1000.
results = {}
for label, lead in leads.items():
    response = platoon.simulate(lead, convoy, store=False, on_vehicle=VehicleMeasurer())
    rows = evaluate(response, scenario=label)
    results[label] = (rows, convoy_summary(response, rows))

print(f"{'lead profile':22s} {'T [s]':>7s} {'lead peak j':>12s} {'worst follower peak j':>22s} {'worst VDV':>10s}")
for label, lead in leads.items():
    rows, summary = results[label]
    print(f"{label:22s} {lead.travel_time:7.2f} {lead.peak_jerk:9.3f} m/s^3 "
          f"{summary['worst_peak_jerk_mps3']:15.3f} m/s^3 {summary['worst_vdv_mps175']:9.4f} m/s^1.75")

# %%
# The convoy-aware profile minimises the worst follower's peak jerk (its objective; VDV is not),
# and never takes longer than the travel time it is given: its lead jerk is piecewise constant
# on 0.5 s steps (``mesh_step``), and a whole number of them fits in T, so it may arrive sooner.
#
# Peak jerk along the convoy. Behind a profile optimised for the lead alone, the followers' jerk
# can grow vehicle by vehicle; the convoy-aware profile is built to keep the worst of them low.
import matplotlib.pyplot as plt

fig, (ax_v, ax_j) = plt.subplots(1, 2, figsize=(11, 4))
for label, lead in leads.items():
    ax_v.plot(lead.t, lead.v, label=label)
    rows, _ = results[label]
    ax_j.plot([r["vehicle"] for r in rows], [r["peak_jerk_mps3"] for r in rows], "o-", label=label)
ax_v.set_xlabel("time [s]")
ax_v.set_ylabel("lead speed [m/s]")
ax_v.set_title("The three lead profiles")
ax_j.set_xlabel("vehicle (1 = behind the lead)")
ax_j.set_ylabel("peak |jerk| [m/s^3]")
ax_j.set_title("Peak jerk of every follower")
ax_j.legend(fontsize=8)
fig.tight_layout()
