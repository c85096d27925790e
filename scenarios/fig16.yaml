description: "Figure 16. The position, velocity, acceleration and jerk of the vehicles in the convoy for a smooth polynomial desired velocity profile (new controller gains, h = 0.6 s)."
extends: base.yaml
profile:
  kind: smooth      # cubic rise and fall, peak 1.72 m/s^2: Table 2 travel time (60.18 s vs 60.26 s)
  distance: 720.0   # [m]
  vmax: 15.4        # [m/s]
platoon:
  controller:
    gains: new
    headway: 0.6
