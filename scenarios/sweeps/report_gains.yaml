# The report's design-space section (evaluation report): the gain plane of the paper's Fig. 12
# coloured by the convoy's worst-vehicle driveability, behind the smooth lead of Fig. 16, at the
# paper's headway 0.6 s and at 1.5 s (above the new gains' minimum string-stable headway 1.25 s).
# A 2 ms grid (the VDV filters need >= 320 Hz) and no minimum-headway search keep it to a few
# seconds in-process; gains_headway.yaml is the full study.
description: "Gain plane (kP, kD) at h = 0.6 s and 1.5 s behind the smooth lead (report section)"
base: fig16
set:
  simulation.dt: 0.002
axes:
  platoon.controller.kp: {logspace: [0.05, 5.0, 8]}      # [1/s^2]
  platoon.controller.kd: {logspace: [0.2, 3.2, 6]}       # [1/s]
  platoon.controller.headway: [0.6, 1.5]                 # [s]
mode: grid
stability: fast
