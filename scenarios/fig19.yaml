description: "Figure 19. Driveability analysis on the US06 drivecycle with the new controller gains for the whole cycle."
extends: base.yaml
profile:
  kind: cycle
  name: us06
platoon:
  controller:
    gains: new
    headway: 0.6
