"""
A gains x headway sweep
=======================

Which PD gains and time headways give this convoy a good ride? A sweep answers it case by case:
one base scenario, axes of scenario keys (anything ``--set`` takes), every combination
simulated, scored and tabulated. ``evaluation.sweep.run`` is the library call behind
``evaluation sweep SPEC``; it runs on Dask (a local cluster of one process per core, or a cluster
of your own), or, as here, in this process (``scheduler="synchronous"``), which for a few dozen
cases costs less than starting workers.
"""

# %%
# The sweep specification
# -----------------------
# A mapping here; a YAML file with the same keys on the command line. The base is the packaged
# scenario of the paper's Fig. 16 (smooth lead, 720 m at 15.4 m/s, five followers).
#
# ``simulation.dt: 0.002`` halves the work: the measures only need the 1-32 Hz band of VDV, which
# a 2 ms grid (500 samples per second) resolves, and the 0.1 s delay is 50 whole steps.
# ``stability: fast`` adds ``sup|Gamma(jw)|`` and the D-stability margin of each gain pair, without
# the minimum string-stable headway search.
from evaluation import sweep

spec = {
    "description": "kP x kD x headway behind the smooth lead of Fig. 16",
    "base": "fig16",
    "set": {"simulation.dt": 0.002},                                  # [s]
    "axes": {
        "platoon.controller.kp": {"linspace": [0.1, 1.0, 4]},       # [1/s^2]
        "platoon.controller.kd": {"linspace": [0.4, 1.6, 4]},       # [1/s]
        "platoon.controller.headway": [0.6, 1.2],                   # [s]
    },
    "mode": "grid",
    "stability": "fast",
}
spec = sweep.load_spec(spec)
print(f"{spec.n_cases()} cases")

# %%
# Run it
# ------
# One row per case, a pandas DataFrame: the case id, the axis values and the convoy's measures
# (worst and mean driveability score [0-10], worst peak jerk [m/s^3], worst VDV [m/s^1.75],
# string amplification, ``sup|Gamma|``, D-stability margin, flags). With ``out=FOLDER`` the rows
# would also go to Parquet as chunks finish, and a rerun into the folder would resume.
df = sweep.run(spec, scheduler="synchronous")
cols = ["platoon.controller.kp", "platoon.controller.kd", "platoon.controller.headway",
        "worst_driveability_score", "worst_peak_jerk_mps3", "peak_gain", "string_stable"]
print(df[cols].sort_values("worst_driveability_score", ascending=False).head(8).to_string(index=False))

# %%
# The gain plane
# --------------
# ``plot_results`` draws the worst driveability score over (kP, kD), one panel per headway, with
# the paper's Fig. 12 on top: the D-stability boundary curves, the string-stability boundary
# ``sup|Gamma(jw)| = 1`` at each panel's headway, and the paper's two gain sets. It writes PNGs (no
# pyplot); we show the one it wrote.
import tempfile

import matplotlib.pyplot as plt

from evaluation.sweep.plot import plot_results

paths = plot_results(df, tempfile.mkdtemp(), spec=spec)
for path in paths:
    image = plt.imread(path)
    fig, ax = plt.subplots(figsize=(image.shape[1] / 100, image.shape[0] / 100))
    ax.imshow(image)
    ax.set_axis_off()
    fig.subplots_adjust(0, 0, 1, 1)

# %%
# The same sweep from the shell, on every core, into a folder it can resume::
#
#     evaluation sweep gains.yaml --out sweeps/gains --plot
