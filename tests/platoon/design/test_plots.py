"""Tests of platoon.design.plots: figures without pyplot, and the admissible side of each boundary."""
from __future__ import annotations

import sys

import numpy as np
import pytest

from platoon.design import DSpec, characteristic_polynomial, d_stable_region, design_figures, run_design
from platoon.model import Controller, Vehicle


@pytest.fixture(scope="module")
def hkg_result():
    return run_design(DSpec(0.5, 0.866, 20.0), Vehicle(), Controller.new(0.6, "filtered"), loop="hkg", n_points=120)


def test_design_figures_are_agg_figures_without_pyplot(hkg_result):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figs = design_figures(hkg_result)
    assert set(figs) == {"region", "poles", "string_gain", "string_set"}
    for fig in figs.values():
        assert isinstance(fig, Figure) and isinstance(fig.canvas, FigureCanvasAgg)
    # No pyplot from platoon.design (python-control, imported by other tests, loads it itself).
    imports = ("import matplotlib.pyplot", "from matplotlib import pyplot", "matplotlib.use(")
    assert not any(bad in line for mod in list(sys.modules) if mod.startswith("platoon.design")
                   for line in open(sys.modules[mod].__file__, encoding="utf-8") for bad in imports)
    # The region figure marks admissible sides with ticked strokes.
    ax = figs["region"].axes[0]
    assert any(line.get_path_effects() for line in ax.get_lines())


@pytest.mark.parametrize("loop,h,spec", [("hkg", 0.6, DSpec(0.5, 0.866, 20.0)), ("kg", 0.0, DSpec(0.5, 0.866, 20.5))])
def test_ticks_face_the_d_stable_set(loop, h, spec):
    """Where one side of a boundary segment is D-stable (every pole in D, by direct root
    computation), the ticked (left) side of the oriented run is that side."""
    from platoon.design.plots import _admissible_runs

    region = d_stable_region(characteristic_polynomial(Vehicle(), loop=loop, headway=h), spec, n_points=200)
    b = region.box
    scale = np.array([b[1] - b[0], b[3] - b[2]])
    checked = 0
    for c in region.curves:
        for P in c.pieces:
            for run in _admissible_runs(region, P):
                z = run / scale
                d = np.diff(z, axis=0)
                n = np.column_stack([-d[:, 1], d[:, 0]]) / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)[:, None]
                mid = 0.5 * (z[:-1] + z[1:])
                left = region.classify(*((mid + 2e-3 * n) * scale).T)
                right = region.classify(*((mid - 2e-3 * n) * scale).T)
                assert not np.any(right & ~left)
                checked += int(np.count_nonzero(left & ~right))
    assert checked > 20  # the set's boundary was seen
