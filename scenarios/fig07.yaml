description: "Figure 7. The convoy simulation for headway time gap of 0.6s for a desired ramp velocity profile with the original controller gains."
extends: base.yaml
profile:
  kind: ramp
  distance: 720.0   # [m] between the stop signs
  vmax: 15.4        # [m/s] (35 mph)
  accel: 3.0        # [m/s^2] the text: "a maximum acceleration of 3 m/s^2" (Table 2 implies 1.72)
platoon:
  controller:
    gains: original
    headway: 0.6
