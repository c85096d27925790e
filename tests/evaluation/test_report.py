"""`evaluation report`: the paper-reproduction report (runs the real report once)."""

import html as htmllib
import json
import re

import pytest

from evaluation import figures, report
from evaluation.scoring import score_key


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "report"
    lines = []
    res = report.build_report(out, pareto_points=4, progress=lines.append)
    return out, res, lines


def test_report_files_and_links(built):
    out, res, lines = built
    md = (out / "index.md").read_text()
    html = (out / "index.html").read_text()
    for section in ("Table 2", "The paper's claims", "Scenarios", "US06", "D-stability", "Travel time against driveability",
                    "Scoring limits"):
        assert section in md and htmllib.escape(section) in html
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert set(images) == set(re.findall(r'<img src="([^"]+)"', html))
    assert len(images) >= 2 * len(report.PAPER_SCENARIOS) + 2 + 2
    for src in images:
        assert "/" not in src and (out / src).stat().st_size > 5000, src     # self-contained: beside index
    assert "http" not in html
    assert len(lines) > 10                                                   # progress was reported


def test_report_tables(built):
    out, res, _ = built
    rows = (out / "driveability.csv").read_text().splitlines()
    assert len(rows) == 1 + 5 * len(report.PAPER_SCENARIOS)
    claims = json.loads((out / "claims.json").read_text())
    assert len(claims) == len(res.claims) >= 30
    assert res.n_hold + res.n_fail + res.n_na == len(claims)
    by = {(c["ref"], c["claim"][:40]): c for c in claims}
    step = next(c for c in claims if c["claim"].startswith("step profile covers"))
    assert step["holds"] is False                                     # 46.1582 s < D / vmax = 46.753 s
    fig5 = next(c for c in claims if c["ref"] == "Fig. 5" and "15 m/s^2" in c["claim"])
    assert fig5["holds"] is True
    assert all(c["holds"] is True or c["holds"] is False or c["holds"] is None for c in by.values())
    md = (out / "index.md").read_text()
    assert "| step | 46.16 | 46.75 |" in md                             # Table 2, paper beside ours


def test_figures_have_no_metadata_and_repeat_bit_for_bit(tmp_path):
    rows = [{"vehicle": i, "driveability_score": 5.0, **{score_key(m): float(i + k) % 10
                                                         for k, m in enumerate(report.PAPER_MEASURES)}}
            for i in range(1, 4)]
    figures.spider(rows, "t", tmp_path / "a.png")
    figures.spider(rows, "t", tmp_path / "b.png")
    data = (tmp_path / "a.png").read_bytes()
    assert data == (tmp_path / "b.png").read_bytes()
    assert b"Software" not in data and b"tIME" not in data


def test_failed_run_leaves_nothing_and_keeps_the_old_report(tmp_path, monkeypatch):
    out = tmp_path / "report"
    out.mkdir()
    (out / "index.md").write_text("old")

    def boom(*args, **kwargs):
        raise ValueError("scenarios/x.yaml: broken")

    monkeypatch.setattr(report, "compare", boom)
    with pytest.raises(ValueError):
        report.build_report(out, progress=None)
    assert (out / "index.md").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report"]


def test_cli_report_bad_limits(tmp_path, capsys):
    from evaluation.cli import main

    lim = tmp_path / "l.yaml"
    lim.write_text("limits:\n  jerk: {best: 0, worst: 1, source: s}\n")
    assert main(["report", "--out", str(tmp_path / "r"), "--limits", str(lim)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(lim) in err[0] and "limits.jerk" in err[0]
    assert not (tmp_path / "r").exists()
