description: "Figure 14. The position, velocity, acceleration and jerk of the vehicles in the convoy for a Ramp velocity profile (new controller gains, h = 0.6 s)."
extends: base.yaml
profile:
  kind: ramp
  distance: 720.0   # [m] between the stop signs
  vmax: 15.4        # [m/s] (35 mph)
  accel: 3.0        # [m/s^2] the text: "a maximum acceleration of 3 m/s^2" (Table 2 implies 1.72)
platoon:
  controller:
    gains: new
    headway: 0.6
