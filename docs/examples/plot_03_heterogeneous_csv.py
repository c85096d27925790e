"""
A mixed convoy behind your own speed trace
==========================================

Real convoys are mixed: a bus with a slower powertrain among cars, a vehicle still on older
controller gains. And the lead rarely drives a textbook profile between two stop signs. This
example writes a speed trace of its own (a CSV, 1 Hz, in km/h), describes the convoy in a
scenario file that builds on the packaged ``base.yaml`` (Table 1's vehicles), overrides two
vehicles with ``per_vehicle``, and scores every vehicle on the paper's six driveability measures.
"""

# %%
# A speed trace and a scenario of your own
# ----------------------------------------
# Everything lives in a temporary folder, as your files would live in yours. Paths inside a
# scenario are relative to the scenario file.
import tempfile
from pathlib import Path

import numpy as np

work = Path(tempfile.mkdtemp())

# A stop-and-go trace: pull away to 40 km/h, slow to 25 for a junction, on to 50, stop.
t_knots = [0, 2, 14, 30, 38, 46, 62, 80, 94, 100]          # [s]
v_knots = [0, 0, 40, 40, 25, 25, 50, 50, 0, 0]             # [km/h]
t = np.arange(0, 101)                                      # 1 Hz samples, as a logger writes them
speed = np.interp(t, t_knots, v_knots)
lines = ["time_s,speed_kmh"] + [f"{ti:g},{vi:.3f}" for ti, vi in zip(t, speed)]
(work / "trace.csv").write_text("\n".join(lines) + "\n")

(work / "mixed.yaml").write_text("""\
description: "Five vehicles behind a logged urban trace; vehicle 3 a bus, vehicle 5 on the original gains"
extends: base.yaml            # the packaged base: Table 1 vehicles, filtered feedforward, 1 ms grid
profile:
  kind: csv
  file: trace.csv             # relative to this file
  speed_unit: kmh             # the header says so too; shown here for a header that does not
platoon:
  vehicles: 5
  controller: {gains: new, headway: 0.8}        # [s]
  per_vehicle:
    3:
      vehicle: {length: 12.0, lag: 0.9}         # a bus: [m], [s]
    5:
      controller: {gains: original}             # kP 4 1/s^2, kD 2 1/s; keeps headway 0.8 s
""")

# %%
# Load, simulate, evaluate
# ------------------------
# ``run_scenario`` loads (and checks every key), simulates and scores each vehicle; with
# ``store=False`` each vehicle is measured as the simulator finishes it and no trajectories are
# kept, which is all a table and a spider plot need.
import platoon
from evaluation.compare import run_scenario, to_markdown

scenario = platoon.load_scenario(work / "mixed.yaml")
for i, (veh, ctl) in enumerate(zip(scenario.platoon.vehicles, scenario.platoon.controllers), 1):
    print(f"vehicle {i}: lag {veh.lag} s, length {veh.length} m, kP {ctl.kp} 1/s^2, kD {ctl.kd} 1/s, h {ctl.headway} s")

result = run_scenario(scenario, store=False)
columns = ["vehicle", "peak_abs_accel_mps2", "peak_jerk_mps3", "vdv_mps175", "kick_mps2",
           "min_gap_m", "driveability_score"]
print(to_markdown(result.rows, columns))

# %%
# The spider plot
# ---------------
# One polygon per vehicle over the six paper measures, each scored 0 (worst) - 10 (best) against
# the limits in ``evaluation/data/limits.yaml``. ``evaluation.figures.spider`` writes a PNG; we
# show it here.
#
# The legend flags every vehicle REVERSED: the paper's linear vehicle model overshoots the final
# stop and rolls back (``min_speed_mps`` below -1 cm/s). Real vehicles brake to a hold; give them
# one with ``vehicle: {standstill: hold}`` in the scenario (its stop then shows as a one-sample
# jerk impulse of a/dt, which the peak jerk measures).
import matplotlib.pyplot as plt

from evaluation import figures

figures.spider(result.rows, scenario.description, work / "spider.png")
fig, ax = plt.subplots(figsize=(7.2, 8.0))
ax.imshow(plt.imread(work / "spider.png"))
ax.set_axis_off()
fig.subplots_adjust(0, 0, 1, 1)

# %%
# The same scenario, varied without editing the file
# --------------------------------------------------
# ``overrides`` are the command line's ``--set key=value``: dotted keys, YAML values, applied
# last. Here a longer headway for everyone; vehicle 5 keeps its own gains.
longer = run_scenario(platoon.load_scenario(work / "mixed.yaml", overrides=["platoon.controller.headway=1.5"]),
                      store=False)
for r0, r1 in zip(result.rows, longer.rows):
    print(f"vehicle {r0['vehicle']}: driveability score {r0['driveability_score']:.2f} at h = 0.8 s, "
          f"{r1['driveability_score']:.2f} at h = 1.5 s")
