description: "Figure 21. US06, first 60 s, new controller gains (h = 0.6 s)."
extends: base.yaml
profile:
  kind: cycle
  name: us06
  window: [0.0, 60.0]   # [s] the first two high acceleration peaks
platoon:
  controller:
    gains: new
    headway: 0.6
