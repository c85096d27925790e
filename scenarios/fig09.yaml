description: "Figure 9. The convoy simulation for headway time gap of 0.6s for a desired smooth velocity profile with the original controller gains."
extends: base.yaml
profile:
  kind: smooth      # cubic rise and fall, peak 1.72 m/s^2: Table 2 travel time (60.18 s vs 60.26 s)
  distance: 720.0   # [m]
  vmax: 15.4        # [m/s]
platoon:
  controller:
    gains: original
    headway: 0.6
