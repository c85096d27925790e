# The paper's design space around Figs 9 and 16: PD gains (kP, kD) x time headway x lead profile,
# behind the paper's five-vehicle convoy (Table 1, filtered feedforward). 13 x 9 x 6 x 2 = 1404
# cases; about 2-5 minutes on 2 cores. Draw it with
#   evaluation sweep gains_headway --out gh --plot
description: "PD gains x headway x lead profile behind the paper's convoy (Figs 9, 12, 16)"
base: fig16
axes:
  platoon.controller.kp: {logspace: [0.05, 5.0, 13]}     # [1/s^2]; the paper's 0.1609 and 4 inside
  platoon.controller.kd: {logspace: [0.2, 3.2, 9]}       # [1/s]; the paper's 0.6575 and 2 inside
  platoon.controller.headway: [0.3, 0.6, 0.9, 1.2, 1.5, 1.8]   # [s]
  profile.kind: [ramp, smooth]
mode: grid
stability: full
