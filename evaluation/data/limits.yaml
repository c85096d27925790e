# Limits that map each driveability measure onto the paper's 0-10 scale (10 best, 0 worst).
#
# Each entry: `best` (scores 10), `worst` (scores 0), `source` (where the numbers come from) and
# optionally `interpolation` (default: the top-level `interpolation`, linear-clipped):
#   linear-clipped: score = 10 * (worst - value) / (worst - best), clipped to [0, 10]
#   log-clipped:    score = 10 * (ln worst - ln value) / (ln worst - ln best), clipped; best and
#                   worst > 0 (for a measure spanning orders of magnitude: the VDV)
# So `best` scores 10, `worst` scores 0, values beyond either end are clipped. A measure where
# higher is better (the initial bump) has best > worst.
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
    worst: 5.0
    source: >-
      Toolkit default (no primary source at hand), by the file's convention: a drop as large as
      the paper's comfortable acceleration band, 2.5 m/s^2 (text around its Fig. 14), scores 5,
      twice it scores 0; no drop scores 10. (The drop is measured to the first trough, not
      within a fixed window, so a whole overshoot-undershoot counts: 2.5 m/s^2 as the worst
      value would score every ramp behind the new gains 0.)
  stumble_mps2:
    best: 0.0
    worst: 5.0
    source: >-
      Toolkit default (no primary source at hand): as for the kick, a drop as large as the
      paper's comfortable acceleration band, 2.5 m/s^2, scores 5, twice it scores 0.
  peak_jerk_mps3:
    best: 0.0
    worst: 4.0
    source: >-
      Wei et al. (2004) as cited by the paper: 2 m/s^3 is an acceptable jerk. It scores 5;
      twice it scores 0 (file convention).
  vdv_mps175:
    best: 0.0413
    worst: 7.79
    interpolation: log-clipped
    source: >-
      Ride comfort over one trip, after ISO 2631-1:1997. The comfort bounds of Annex C are
      frequency-weighted r.m.s. accelerations a_w; they are carried over to a dose with the
      standard's estimated VDV (Annex B, where it links its r.m.s. and VDV guidance), eVDV = 1.4 a_w T^(1/4), over one
      trip between stop signs, T = 60 s (Table 2 of the paper: 46-60 s; T^(1/4) = 2.783). Best:
      the perception threshold of Annex C.3, 0.015 m/s^2 peak (r.m.s. 0.0106 m/s^2 for a
      sinusoid) -> 1.4 x 0.0106 x 2.783 = 0.0413 m/s^1.75 (an imperceptible trip scores 10).
      Worst: "extremely uncomfortable" of Annex C.2.3, a_w > 2 m/s^2 -> 1.4 x 2 x 2.783 =
      7.79 m/s^1.75. Logarithmic interpolation, because the range spans a factor of 190: on it
      "not uncomfortable" (a_w < 0.315 m/s^2, eVDV 1.23) scores 3.5 and "uncomfortable" (1 m/s^2,
      eVDV 3.90) 1.3; a linear scale would put every packaged trip with h = 0.6 s above 9.6. A 10-minute
      drive cycle (US06) has T^(1/4) 1.78 x larger, so its scores are about 1.1 lower than a
      60 s exposure's would be. The health guidance caution zone of Annex B.3.1 (8.5-17
      m/s^1.75) is for daily exposure and far above any one trip.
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
