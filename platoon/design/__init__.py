"""D-stability design of the CACC PD gains by the parameter-space method, and string stability.

The follower loop's characteristic polynomial (delay by a Pade approximant) is affine in the gains,
p(s; kP, kD) = A(s) + kP B(s) + kD C(s). A root crosses the boundary dD of the D-region
(settling Re s <= -sigma, damping >= zeta, bandwidth |s| <= omega_max; paper Fig. 11) exactly
where the gains lie on the image of dD in the (kP, kD) plane, which for an affine p is found in
closed form point by point (Ackermann et al. 2002). Those curves cut the gain plane into cells
with a constant number of poles in D; the cells with all of them in D form the D-stable set
(paper Fig. 12), and its poles are mapped back for the chosen gains (Fig. 13).

Modules
-------
=============== ==================================================================================
`stability`     characteristic polynomial, Pade approximant, exact quasi-polynomial roots, string
                stability sup|Gamma(jw)| (Gamma: `platoon.model.string_transfer`), minimum
                string-stable headway; `DesignError`, the one error of the subpackage
`region`        `DSpec`, the boundary curves and the D-stable set `DRegion`, recommended gains
`arrangement`   the planar geometry behind `region` (curves split at crossings, loops, inside tests)
`study`         `run_design` -> `DesignResult`: paper gains, recommended or least-violating gains,
                the smallest feasible bandwidth, string stability over the gain plane
`plots`         the figures (`design_figures(result)`), on Agg canvases without pyplot
`cli`           the ``platoon design`` subcommand
=============== ==================================================================================
"""
from __future__ import annotations

from .plots import design_figures, plot_pole_map, plot_region, plot_string_gain
from .region import (CURVE_LABELS, PAPER_OMEGA_MAX, PAPER_SIGMA, PAPER_ZETA, BoundaryCurve, DRegion, DSpec,
                     complex_boundary, d_stable_region, pole_margins, real_boundary, recommended_gains)
from .stability import (LOOPS, STRING_TOL, CharacteristicPolynomial, DesignError, StringStability,
                        characteristic_polynomial, exact_roots, follower_stable, min_string_stable_headway,
                        pade_coefficients, string_stability)
from .study import (CRITERION_FALLBACK, CRITERION_INSCRIBED, DesignResult, GainReport, analyse_gains,
                    least_violating_gains, min_feasible_omega_max, relaxed_region, run_design, string_peak_grid)

__all__ = ["DesignError", "LOOPS", "STRING_TOL", "pade_coefficients", "CharacteristicPolynomial",
           "characteristic_polynomial", "exact_roots", "StringStability", "follower_stable", "string_stability",
           "min_string_stable_headway", "PAPER_SIGMA", "PAPER_ZETA", "PAPER_OMEGA_MAX", "CURVE_LABELS", "DSpec",
           "pole_margins", "BoundaryCurve", "complex_boundary", "real_boundary", "DRegion", "d_stable_region",
           "recommended_gains", "string_peak_grid", "least_violating_gains", "min_feasible_omega_max", "GainReport",
           "analyse_gains", "DesignResult", "CRITERION_INSCRIBED", "CRITERION_FALLBACK", "run_design",
           "relaxed_region", "plot_region", "plot_pole_map", "plot_string_gain", "design_figures"]
