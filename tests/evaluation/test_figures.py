"""Figures a reviewer would accept: no text of a spider plot overlaps another, titles are whole."""

from __future__ import annotations

import itertools

import pytest

from evaluation import figures, report
from evaluation.scoring import score_key

LONG_TITLE = ("Figure 18. The position, velocity, acceleration and jerk of the vehicles in the convoy for a step "
              "desired velocity profile (new controller gains, h = 0.6 s), with every flag raised")


def _rows(n: int) -> list[dict]:
    return [{"vehicle": i, "driveability_score": 5.0, "collided": i == n, "reversed": True,
             **{score_key(m): float(i + k) % 10 for k, m in enumerate(report.PAPER_MEASURES)}}
            for i in range(1, n + 1)]


def _texts(fig):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    out, seen = [], set()
    from matplotlib.text import Text

    for artist in fig.findobj(Text):
        if id(artist) in seen or not artist.get_visible() or not artist.get_text().strip():
            continue
        seen.add(id(artist))
        out.append((artist.get_text(), artist.get_window_extent(renderer)))
    return out


@pytest.mark.parametrize("vehicles", [1, 5, 10])
def test_spider_texts_do_not_overlap_and_stay_on_the_page(vehicles):
    fig = figures.spider_figure(_rows(vehicles), LONG_TITLE)
    texts = _texts(fig)
    width, height = fig.canvas.get_width_height()
    for text, box in texts:
        assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= width and box.y1 <= height, f"{text!r} leaves the page"
    for (ta, a), (tb, b) in itertools.combinations(texts, 2):
        assert not a.overlaps(b), f"{ta!r} overlaps {tb!r}"
    title = fig._suptitle.get_text()
    assert " ".join(title.split()).startswith(" ".join(LONG_TITLE.split()))  # wrapped, not cut
