"""
String stability and the D-region for your vehicle
==================================================

The paper designs its "new" gains (kP = 0.1609 1/s^2, kD = 0.6575 1/s) for Table 1's vehicle
(lag tau = 0.5 s, delay phi = 0.1 s) by placing the follower loop's poles in a D-region:
settling Re s <= -0.5 1/s, damping >= 0.866, bandwidth ``|s| <= 20`` rad/s (its Figs 11-13).
A different vehicle needs its own answer to two questions: does a convoy of it amplify a
disturbance along the string (``sup |Gamma(jw)|`` over w above 1), and which gains put its poles
where the D-region asks. Here: a vehicle with communication link: a quicker powertrain (tau = 0.4 s) behind a longer delay (phi = 0.15 s).
"""

# %%
# Your vehicle and controller
# ---------------------------
import numpy as np

import platoon
from platoon import design
from platoon.model import string_transfer

mine = platoon.Vehicle(length=4.5, standstill_gap=5.0, lag=0.4, delay=0.15)   # [m], [m], [s], [s]
paper_new = platoon.Controller.new(headway=0.6)            # the paper's new gains, h = 0.6 s
print(f"kP {paper_new.kp} 1/s^2, kD {paper_new.kd} 1/s, h {paper_new.headway} s, "
      f"feedforward {paper_new.feedforward}")

# %%
# String stability: the peak of the string gain
# ---------------------------------------------
# Gamma(s) = X_i / X_(i-1) is the transfer from one vehicle's position to its follower's (exact
# delay). ``|Gamma(jw)| > 1`` at some frequency w [rad/s] means a disturbance at that frequency grows
# from vehicle to vehicle; the minimum string-stable headway is the shortest h at which it does
# not, for these gains and this feedforward.
for who, veh in (("Table 1 car", platoon.Vehicle()), ("your vehicle", mine)):
    ss = design.string_stability(veh, paper_new)
    h_min = design.min_string_stable_headway(veh, paper_new)
    print(f"{who:12s}: sup|Gamma| {ss.peak_gain:.3f} at {ss.peak_freq:.3f} rad/s, "
          f"string stable: {ss.string_stable}; minimum string-stable headway {h_min:.3f} s")

# %%
# ``|Gamma(jw)|`` over frequency on your vehicle, for a few headways. This one uses pyplot, so the
# gallery shows it like any matplotlib figure.
import matplotlib.pyplot as plt

w = np.logspace(-2, 1.5, 600)                     # [rad/s]
fig_gain, ax = plt.subplots(figsize=(7, 4))
for h in (0.6, 1.2, 2.4):
    ctl = platoon.Controller.new(headway=h)
    ax.semilogx(w, np.abs(string_transfer(1j * w, mine, ctl)), label=f"h = {h} s")
ax.axhline(1.0, color="k", lw=0.8, ls="--")
ax.set_xlabel("frequency w [rad/s]")
ax.set_ylabel("|Gamma(jw)| [-]")
ax.set_title("String gain, the paper's new gains, filtered feedforward")
ax.legend()
fig_gain.tight_layout()

# %%
# The D-region of your vehicle
# ----------------------------
# ``run_design`` maps the D-region's boundaries into the (kP, kD) plane (parameter-space method,
# first-order Pade delay) and reports the paper's gains, recommended gains and the string
# stability of the analysed controller. For Table 1's car the set is empty: its Pade pole sits at
# -2/phi = -20 1/s, on the 20 rad/s bandwidth bound. Your vehicle's sits at -2/0.15 = -13.3 1/s,
# inside it, so the set can open; whether it does depends on the other bounds, hence the check.
#
# The D-region's loop is 1 + K G (the paper's Fig. 13 fits it), which has no headway in it;
# string stability does depend on h. So analyse the controller at h = 1.2 s, just above the
# minimum string-stable headways found above.
spec = design.DSpec(sigma=0.5, zeta=0.866, omega_max=20.0)   # [1/s], [-], [rad/s]
result = design.run_design(spec, mine, platoon.Controller.new(headway=1.2), n_points=200)
print("D-stable set empty" if result.region.empty else
      f"D-stable set: kP {result.region.extent[0]:.4g}..{result.region.extent[1]:.4g} 1/s^2, "
      f"kD {result.region.extent[2]:.4g}..{result.region.extent[3]:.4g} 1/s")
print(f"paper gains inside D: {result.paper.inside}")
if result.recommended is not None:
    print(f"recommended: kP {result.recommended.kp:.4f} 1/s^2, kD {result.recommended.kd:.4f} 1/s "
          f"(inside D: {result.recommended.inside})")
print(f"paper gains at h = 1.2 s: sup|Gamma| {result.string.peak_gain:.3f}, "
      f"string stable: {result.string.string_stable}")

# %%
# The poles of the paper's and the recommended gains against the D-region (the Fig. 13
# analogue; the Pade pole is the one far left).
from platoon.design import plots

pole_fig = plots.pole_figure(result)

# %%
# The D-region in the gain plane (the Fig. 12 analogue; ticks mark each boundary's admissible
# side), with the gains that are string stable at h = 1.2 s hatched. A gain pair in both the grey
# set and the hatching places every pole in D *and* keeps the convoy string stable; at h = 0.6 s
# no gain pair of this window is string stable, so the hatching is a property of the headway as
# much as of the gains.
region_fig = plots.string_set_figure(result, n_grid=40)
