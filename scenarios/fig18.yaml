description: "Figure 18. Driveability analysis on the US06 drive cycle (original controller gains, h = 0.6 s)."
extends: base.yaml
profile:
  kind: cycle
  name: us06
platoon:
  controller:
    gains: original
    headway: 0.6
