"""Benchmark of the parameter-space D-stable region (issue: 400 points per curve in < 1 s).

Times, in one run, our ``d_stable_region`` (two passes, 400 points per boundary curve) and two
gridding baselines that classify the same window by computing roots at every grid point: a
400 x 400 grid with batched companion-matrix eigenvalues (NumPy's best) and a 100 x 100 grid
with ``numpy.roots`` per point (the straightforward loop). Also times the string-stability
analysis. Prints absolute medians and ratios. Run by hand: ``python benchmarks/bench_design.py``.
"""
from __future__ import annotations


import numpy as np
from _timing import median_time  # noqa: E402  (benchmarks/ is sys.path[0] when run as a script)

from platoon.design import (DSpec, characteristic_polynomial, d_stable_region, exact_roots, min_string_stable_headway,
                            recommended_gains, string_stability)
from platoon.model import Controller, Vehicle

VEHICLE = Vehicle()  # Table 1
NEW = Controller.new(0.6, "filtered")  # the paper's new gains, h 0.6 s


def main() -> None:
    cases = [("1 + K G, omega_max 20 (empty)", characteristic_polynomial(VEHICLE, loop="kg"), DSpec(0.5, 0.866, 20.0)),
             ("1 + K G, omega_max 20.5", characteristic_polynomial(VEHICLE, loop="kg"), DSpec(0.5, 0.866, 20.5)),
             ("1 + H K G, h 0.6 s", characteristic_polynomial(VEHICLE, loop="hkg", headway=0.6), DSpec(0.5, 0.866, 20.0))]
    print(f"{'case':34s} {'region [ms]':>12s} {'grid 400^2 eig [ms]':>20s} {'grid 100^2 np.roots [ms]':>25s}"
          f" {'x eig':>7s} {'x roots':>8s}")
    for name, poly, spec in cases:
        t_region = median_time(lambda: d_stable_region(poly, spec, n_points=400), repeat=7)
        reg = d_stable_region(poly, spec, n_points=400)
        b = reg.box if not reg.empty else (0.0, 1.0, 0.0, 2.0)
        kp, kd = np.meshgrid(np.linspace(b[0], b[1], 400), np.linspace(b[2], b[3], 400), indexing="ij")
        t_eig = median_time(lambda: spec.contains(poly.roots_batch(kp.ravel(), kd.ravel())), repeat=3)
        kp1, kd1 = np.meshgrid(np.linspace(b[0], b[1], 100), np.linspace(b[2], b[3], 100), indexing="ij")

        def loop():
            for a, c in zip(kp1.ravel(), kd1.ravel()):
                spec.contains(np.roots(poly.coefficients(a, c)))

        t_roots = median_time(loop, repeat=3)
        print(f"{name:34s} {1e3 * t_region:12.1f} {1e3 * t_eig:20.1f} {1e3 * t_roots:25.1f}"
              f" {t_eig / t_region:7.1f} {t_roots / t_region:8.1f}")
    poly = characteristic_polynomial(VEHICLE, loop="hkg", headway=0.6)
    reg = d_stable_region(poly, DSpec())
    print(f"recommended_gains (inscribed circle): {1e3 * median_time(lambda: recommended_gains(reg), 3):.1f} ms")
    print(f"exact_roots (quasi-polynomial, verified count): "
          f"{1e3 * median_time(lambda: exact_roots(VEHICLE, NEW, loop='hkg'), repeat=7):.1f} ms")
    print(f"string_stability (sup|Gamma|, exact delay): "
          f"{1e3 * median_time(lambda: string_stability(VEHICLE, NEW), repeat=7):.1f} ms")
    print(f"min_string_stable_headway (bisection to 1e-4 s): "
          f"{1e3 * median_time(lambda: min_string_stable_headway(VEHICLE, NEW), 3):.1f} ms")


if __name__ == "__main__":
    main()
