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


# --- the page in a real browser (issue 15 item 4) -------------------------------------------------
# Headless Chromium loads a copy of index.html with a probe script that records, after every image
# has loaded or failed, what a reader would see; --dump-dom hands the record back. .ci/run installs
# Debian's chromium and sets REQUIRE_BROWSER=1, so CI runs these; elsewhere they skip without one.

PROBE = """<script>
window.__errors = [];
window.addEventListener("error", e => window.__errors.push(String(e.message || (e.target && e.target.src) || e)), true);
const __consoleError = console.error;
console.error = (...a) => { window.__errors.push(a.join(" ")); __consoleError(...a); };
window.addEventListener("load", () => {
  const imgs = [...document.images];
  const record = {
    width: window.innerWidth,
    scroll_width: document.documentElement.scrollWidth,
    images: imgs.length,
    broken: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute("src").slice(0, 60)),
    tables: [...document.querySelectorAll("table")].map(t => t.querySelectorAll("tbody tr, tr").length),
    text_backticks: (document.body.innerText.match(/`/g) || []).length,
    errors: window.__errors,
  };
  parent.postMessage(JSON.stringify(record), "*");
});
</script>"""

# Headless Chromium will not open a window narrower than 500 px, so the page is viewed in a frame
# of the exact width; the frame posts its record to this host page, which --dump-dom returns.
HOST = """<html><body style="margin:0">
<iframe src="{src}" width="{width}" height="900" style="border:0"></iframe>
<script>
window.addEventListener("message", e => {{
  const pre = document.createElement("pre");
  pre.id = "probe";
  pre.textContent = e.data;
  document.body.appendChild(pre);
}});
</script></body></html>"""


def _chromium():
    import os
    import shutil

    exe = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if exe is None:
        if os.environ.get("REQUIRE_BROWSER") == "1":
            pytest.fail("REQUIRE_BROWSER=1 but no chromium on PATH (.ci/run installs Debian's chromium)")
        pytest.skip("no headless browser (chromium) on this machine")
    return exe


def _view(page, width: int) -> dict:
    import subprocess

    html = page.read_text()
    probe = page.with_name(f"_probe_{width}.html")  # beside index.html: relative image paths resolve
    host = page.with_name(f"_host_{width}.html")
    probe.write_text(html.replace("<head>", "<head>" + PROBE, 1))
    host.write_text(HOST.format(src=probe.name, width=width))
    try:
        out = subprocess.run([_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                              "--disable-extensions", "--disable-background-networking",
                              "--allow-file-access-from-files", f"--window-size={width + 100},1000",
                              "--virtual-time-budget=20000", "--dump-dom", host.as_uri()],
                             capture_output=True, text=True, timeout=120)
    finally:
        probe.unlink()
        host.unlink()
    m = re.search(r'<pre id="probe">(.*?)</pre>', out.stdout, re.S)
    assert m, f"the probe did not report (chromium exit {out.returncode}): {out.stderr[-500:]}"
    return json.loads(htmllib.unescape(m.group(1)))


@pytest.mark.parametrize("width", [400, 1600])
def test_report_in_headless_chromium(built, width):
    out, res, _ = built
    assert '<meta name="viewport"' in (out / "index.html").read_text()
    seen = _view(out / "index.html", width)
    assert seen["width"] == width and seen["errors"] == []
    assert seen["broken"] == [] and seen["images"] >= 2 * len(report.PAPER_SCENARIOS) + 4
    assert seen["scroll_width"] <= seen["width"], f"horizontal scroll at {width} px: page is {seen['scroll_width']} px"
    assert seen["text_backticks"] == 0                                   # code spans, not literal markup
    assert max(seen["tables"]) >= len(res.claims) + 1                    # every claim row (plus the header)


def test_self_contained_page_in_headless_chromium(tmp_path, built):
    # the embedding that `evaluation report --self-contained` uses, on the report's own figures:
    # the page is viewed in a folder of its own, with nothing beside it
    from evaluation.document import Document

    out, _, _ = built
    pngs = sorted(p.name for p in out.glob("*.png"))[:3]
    doc = Document("embedded")
    doc.para("Figures embedded as data URIs, `code` as code.")
    for name in pngs:
        doc.image(name, name)
    alone = tmp_path / "alone"
    alone.mkdir()
    (alone / "index.html").write_text(doc.html(embed_from=out))
    seen = _view(alone / "index.html", 400)
    assert seen["broken"] == [] and seen["errors"] == [] and seen["images"] == len(pngs) == 3
    assert seen["scroll_width"] <= seen["width"] and seen["text_backticks"] == 0


def test_cli_report_json(tmp_path, capsys, monkeypatch):
    """`evaluation report --json`: the verdict as one JSON object, the same counts as the line."""
    from evaluation import cli

    def fake_build(out, limits, pareto_points, progress, self_contained):
        (tmp_path / "r").mkdir()
        (tmp_path / "r" / "index.html").write_text("<html></html>")
        claim = report.cl.Claim("Fig. 5", "a claim", "15", "44", ">= 15", True)
        return report.ReportResult(tmp_path / "r", (claim,), 1, 0, 0)

    monkeypatch.setattr(report, "build_report", fake_build)
    assert cli.main(["report", "--out", str(tmp_path / "r"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert (doc["claims_hold"], doc["claims_fail"], doc["claims_na"]) == (1, 0, 0)
    assert doc["files"] == ["index.html"] and doc["claims"][0]["holds"] is True and doc["out"] == str(tmp_path / "r")
