# Limits that map each driveability measure onto the paper's 0-10 scale (10 best, 0 worst).
#
# Interpolation: score = 10 * (worst - value) / (worst - best), clipped to [0, 10]; so `best`
# scores 10, `worst` scores 0, values beyond either end are clipped. A measure where higher is
# better (the initial bump) has best > worst.
#
# Convention where the literature gives one "acceptable" or "caution" value L for a
# lower-is-better measure: best = 0 and worst = 2 L, so L itself scores 5 (mid-scale).
#
# The paper (Tamilarasan & Guvenc 2017) says only that "the limits for normalization are chosen
# from the literature" and does not list them; these are ours, each with its source or its
# reasoning. Pass your own file with `--limits FILE` (same schema; measures you leave out keep
# these values; unknown keys are an error).
description: Default driveability limits of the convoy-driveability toolkit
interpolation: linear-clipped
limits:
  response_time_s:
    best: 0.0
    worst: 2.5
    source: >-
      Toolkit default (Wei et al. 2004, the paper's source for this measure, is not at hand).
      0 s scores 10; 2.5 s, the design perception-reaction time of a human driver (AASHTO,
      A Policy on Geometric Design of Highways and Streets, 2011, sec. 3.2.2), scores 0.
  initial_bump_mps3:
    best: 2.0
    worst: 0.0
    source: >-
      Higher is better (the paper: a higher bump means a faster convoy start). 2 m/s^3, the
      acceptable jerk of Wei et al. as cited by the paper (section Jerk), scores 10: a steeper
      mean rise gains responsiveness only by exceeding the acceptable jerk, which the jerk
      measure penalises. No rise (0 m/s^3) scores 0. Toolkit choice.
  kick_mps2:
    best: 0.0
    worst: 2.5
    source: >-
      Toolkit default (no primary source at hand): a drop as large as the paper's comfortable
      acceleration band, 2.5 m/s^2 (text around its Fig. 14), scores 0; no drop scores 10.
  stumble_mps2:
    best: 0.0
    worst: 2.5
    source: >-
      Toolkit default (no primary source at hand): as for the kick, a drop as large as the
      paper's comfortable acceleration band, 2.5 m/s^2, scores 0.
  peak_jerk_mps3:
    best: 0.0
    worst: 4.0
    source: >-
      Wei et al. (2004) as cited by the paper: 2 m/s^3 is an acceptable jerk. It scores 5;
      twice it scores 0 (file convention).
  vdv_mps175:
    best: 0.0
    worst: 17.0
    source: >-
      ISO 2631-1:1997 Annex B (B.3.1), health guidance caution zone 8.5-17 m/s^1.75: its lower
      bound scores 5, its upper bound 0. These are daily-exposure bounds, so a single trip
      of a minute or two scores close to 10.
  rms_weighted_accel_mps2:
    best: 0.315
    worst: 2.0
    source: >-
      ISO 2631-1:1997 Annex C (C.2.3), comfort reactions to the frequency-weighted r.m.s.
      acceleration: below 0.315 m/s^2 "not uncomfortable" scores 10, above 2 m/s^2 "extremely
      uncomfortable" scores 0.
  peak_abs_accel_mps2:
    best: 0.0
    worst: 5.0
    source: >-
      The paper's comfortable acceleration range of +-2.5 m/s^2 (text around its Fig. 14):
      2.5 m/s^2 scores 5, twice it scores 0 (file convention).
  time_outside_comfort_s:
    best: 0.0
    worst: 5.0
    source: >-
      Toolkit default: time with |a| > 2.5 m/s^2 (the paper's comfortable range); 0 s scores
      10, 5 s (about one acceleration phase of the paper's ramp) scores 0.
