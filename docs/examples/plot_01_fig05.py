"""
Reproduce the paper's Fig. 5
============================

Fig. 5 of Tamilarasan & Guvenc (SAE 2017-01-0111) is the convoy that goes wrong: five CACC
vehicles with the original gains (kP = 4 1/s^2, kD = 2 1/s) at a short time headway
h = 0.3 s, behind a ramp lead profile (720 m, 15.4 m/s, 3 m/s^2). The paper says one of the
followers accelerates at more than 15 m/s^2 and that the oscillations grow along the convoy.

Every paper figure ships as a scenario (``fig05`` ... ``fig21``), so reproducing it is a load and
a simulation.
"""

# %%
# Load and simulate
# -----------------
# ``load_scenario`` resolves ``extends: base.yaml`` (Table 1's vehicles, filtered feedforward,
# a 1 ms grid) and checks every key; the scenario knows its own horizon.
import platoon

scenario = platoon.load_scenario("fig05")
print(scenario.description)
print(f"grid {scenario.dt * 1e3:g} ms, horizon {scenario.duration:.1f} s, "
      f"{scenario.platoon.n} followers, h = {scenario.platoon.controllers[0].headway} s")

response = scenario.simulate()   # keeps the trajectories: we plot them below

# %%
# The paper's claim against ours
# ------------------------------
# Peak ``|a|`` per follower [m/s^2]. The string amplification is the last follower's peak ``|a|`` over
# the first's: above 1 means the convoy amplifies the lead's disturbance (string instability).
for s in response.summaries:
    print(f"vehicle {s['vehicle']}: peak |a| {s['peak_abs_accel_mps2']:6.2f} m/s^2, "
          f"peak jerk {s['peak_jerk_mps3']:7.2f} m/s^3")

worst = max(s["peak_abs_accel_mps2"] for s in response.summaries)
print(f"paper: a follower above 15 m/s^2; ours: {worst:.1f} m/s^2 -> "
      f"{'holds' if worst > 15 else 'does not hold'}")
print(f"string amplification {response.string_amplification:.2f} (> 1: the oscillation grows)")

# %%
# The convoy figure
# -----------------
# The four panels of the paper's convoy figures: position [m], speed [m/s], acceleration [m/s^2]
# and jerk [m/s^3] of every vehicle, the lead's desired profile in black. ``t_max`` crops the
# horizon to the launch, where the oscillation lives.
import platoon.plots

fig = platoon.plots.convoy_figure(response, scenario.description, t_max=20.0)

# %%
# In a script of your own, ``fig.savefig("fig05.png")`` writes it (the figure sits on an Agg
# canvas: no window opens). ``platoon simulate fig05 --out out/fig05`` does the same from the
# shell, with the trajectories and the summary table beside the figure.
