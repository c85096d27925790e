description: "Figure 20. Driveability analysis on the US06 drivecycle focused on the first two high peak acceleration (0-60sec) with original controller gains."
extends: base.yaml
profile:
  kind: cycle
  name: us06
  window: [0.0, 60.0]   # [s] the first two high acceleration peaks
platoon:
  controller:
    gains: original
    headway: 0.6
