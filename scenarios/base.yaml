# The paper's convoy (Tamilarasan & Guvenc 2017, Table 1 and section "CACC controller
# parameters"): five vehicles behind a virtual lead that drives the desired profile exactly.
# Every figure scenario extends this file and sets its profile, gains and headway.
description: "Base convoy: five Table 1 vehicles, CACC with filtered feedforward, 1 ms grid"
platoon:
  vehicles: 5
  vehicle:
    length: 10.0          # L [m]
    standstill_gap: 10.0  # r [m]
    lag: 0.5              # tau [s]
    delay: 0.1            # phi [s]
  controller:
    gains: original       # kP = 4 [1/s^2], kD = 2 [1/s]; "new": kP = 0.1609, kD = 0.6575
    headway: 0.6          # h [s]
    feedforward: filtered # F = 1/(h s + 1): reproduces the paper (tests/platoon/test_paper.py)
  lead: virtual
simulation:
  dt: 0.001               # [s]
