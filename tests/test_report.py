"""The report's rendering: markdown tables, figures, and a self-contained HTML page."""

import base64
import re

import pytest

from sphverify.report.figures import convergence_figure
from sphverify.report.render import table, to_html


def test_table_has_a_row_per_entry():
    text = table(["N", "L2"], [[10, "1e-2"], [20, "2.5e-3"]])
    lines = text.splitlines()
    assert lines[0] == "| N | L2 |" and len(lines) == 4


def test_html_embeds_every_figure(tmp_path):
    fig = convergence_figure(tmp_path / "fig" / "c.png", "test",
                             [("m", [10, 20, 40], [1e-2, 2.5e-3, 6.25e-4])])
    text = "# Report\n\n" + table(["a"], [["PASS"]]) + "\n\n![c](fig/c.png) ![c](fig/c.png)\n"
    html = to_html(text, tmp_path, "t")
    data = base64.b64encode(fig.read_bytes()).decode()
    # self-contained: both references replaced by the image's bytes, no file path left
    assert html.count(f"data:image/png;base64,{data}") == 2
    assert 'src="fig/' not in html
    assert '<td class="pass">PASS</td>' in html


def test_missing_figure_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing"):
        to_html("![x](fig/none.png)", tmp_path, "t")


@pytest.mark.slow
def test_quick_report_builds_every_section(tmp_path):
    """The whole report pipeline end to end, as a user runs it (the quick preview, about a
    minute): every case and section is written, none raised, and the HTML embeds every
    figure. It runs the command in a fresh interpreter, as a user does."""
    import subprocess
    import sys

    result = subprocess.run([sys.executable, "-m", "sphverify.cli", "report", "--quick",
                             "--no-store", "--out", str(tmp_path)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-2000:]
    text = (tmp_path / "README.md").read_text()
    for heading in ("## Summary", "## The SPH sphere", "## Radiative free surface",
                    "## Stellar references", "## The radiating star", "## Stability",
                    "### The paper's claims on the bar"):
        assert heading in text, heading
    assert "**ERROR**" not in text and "Cases that raised" not in text
    assert 'src="fig/' not in (tmp_path / "index.html").read_text()
    # every heading is its own anchor: none repeats (the sphere study's and a case's did)
    from collections import Counter

    from sphverify.report.render import slug
    headings, fenced = [], False
    for line in text.splitlines():
        fenced ^= line.startswith("```")
        if not fenced and re.match(r"#{1,6} ", line):
            headings.append(slug(line.lstrip("#")))
    anchors = Counter(headings)
    assert not [a for a, count in anchors.items() if count > 1], anchors.most_common(3)
    # the grid cases' GCI tables, their data beside the figures, the pinned references named
    assert "Grid convergence index" in text and "(fig/slab-robin-gci.csv)" in text
    assert (tmp_path / "fig" / "slab-robin-gci.csv").is_file()
    assert "the pinned file `references/pinned-slab-radiative.json`" in text


def _job(value):
    return value * 2


def _blas_threads(_):
    import os

    return os.environ.get("OPENBLAS_NUM_THREADS")


def test_report_pool_survives_numba_threads_and_shares_equal_jobs():
    """The report's pool starts its workers from a fresh interpreter: forking a process in
    which numba's OpenMP layer has started (a parallel rate, here) broke a forked pool
    ("BrokenProcessPool"). Equal jobs submitted twice (a case section and the sphere study
    ask for the same runs) share one future."""
    import numpy as np

    from sphverify.report.build import _pool, _Shared
    from sphverify.sph import conduction_operator

    x = np.linspace(0.0, 1.0, 200)[:, None]
    conduction_operator(x, 0.005, 1.0, 0.0075).rate(x[:, 0] ** 2, 1.0, parallel=True)
    shared = _Shared(_pool(2))
    try:
        first, again, other = shared.submit(_job, 3), shared.submit(_job, 3), shared.submit(_job, 4)
        assert first is again and first is not other
        assert (first.result(), other.result()) == (6, 8)
        assert shared.submit(_blas_threads, 0).result() == "1"
    finally:
        shared.shutdown()


def test_verdicts_say_what_they_mean():
    from sphverify.report.case_section import band_in_words, verdict_label
    from sphverify.expected import Band

    assert (verdict_label(True), verdict_label(False)) == ("PASS", "FAIL")
    # a negative result predicted to fail its band: failing confirms it, passing refutes it
    assert verdict_label(False, "the double summation") == "predicted failure, confirmed"
    assert verdict_label(True, "the double summation") == "predicted failure, refuted"
    assert band_in_words(Band(2.0, 0.2, 1e-3)) == "order 2 ± 0.2, error ≤ 1.0e-03"
    assert band_in_words(Band(None, 0.0, 0.05)) == "error ≤ 5.0e-02"
    # a floor at the finest pair is its own verdict, not PASS
    from sphverify.verify import check_band
    stalled = check_band(Band(2.0, 0.3, 1e-2), [10, 20, 40, 80, 160],
                         [1.6e-1, 4e-2, 1e-2, 2.5e-3, 1.5e-3])
    assert verdict_label(stalled) == "stalled at N = 160"


def test_the_star_case_is_judged_on_its_balance_and_luminosity_too():
    # a star within its profile band that radiates a quarter of what it generates (the
    # report's hydrostatic star at 3544 particles) is not a radiating equilibrium figure
    from sphverify.report.cases import report_cases
    from sphverify.verify.star import check_requirements

    star = next(case for case in report_cases() if case.scene == "sph-star")
    unbalanced = {"luminosity": 0.260, "generation": 0.996, "luminosity_ode": 1.0}
    balanced = {"luminosity": 0.99, "generation": 0.995, "luminosity_ode": 1.0}
    missed = check_requirements(star.requirements, unbalanced)
    assert len(missed) == 2 and "balance" in missed[0] and "L_sph/L_ode" in missed[1]
    assert check_requirements(star.requirements, balanced) == []


def test_contents_links_reach_their_sections_in_markdown_and_html(tmp_path):
    from sphverify.report.build import _contents

    body = ["## Summary", "", "text", "## Heat diffusion cases\n\n### a case\n",
            "## Stability: explicit time-step limits (Brookshaw 1994, linear stability)\n"]
    contents = _contents(body)
    assert "- [Summary](#summary)" in contents
    html = to_html(contents + "\n".join(body), tmp_path, "t")
    for anchor in re.findall(r"\(#([^)]+)\)", contents):
        assert f'id="{anchor}"' in html, anchor
    assert "a case" not in contents  # only the top-level sections


def _chromium():
    from sphverify.report.browser import browser

    return pytest.mark.skipif(browser() is None, reason="Chromium is not installed")


@_chromium()
def test_html_report_loads_every_figure_without_sideways_scrolling(tmp_path):
    """The report page in headless Chromium at 1280 px: a wide table and a figure, the page no
    wider than the window; and the check itself sees a broken figure and a too-wide page."""
    from sphverify.report.browser import check_html

    (tmp_path / "fig").mkdir()
    convergence_figure(tmp_path / "fig" / "c.png", "t", [("m", [10, 20], [1e-2, 2.5e-3])])
    wide = table([f"column {i}" for i in range(18)], [[f"{1e-3 * i:.3e}" for i in range(18)]])
    page = tmp_path / "index.html"
    page.write_text(to_html("# Report\n\n" + wide + "\n\n![c](fig/c.png)\n", tmp_path, "t"))
    measured = check_html(page)
    # the 18 columns fit the page's column: their cells wrap instead of hiding the last ones
    assert measured["ok"] and measured["images"] == 1 and measured["broken"] == 0, measured
    assert measured["tables"] == 1 and measured["wide_tables"] == 0, measured
    bad = tmp_path / "bad.html"
    bad.write_text('<html><body><img src="missing.png"><div style="width:3000px">x</div>'
                   '<div style="width:300px; overflow-x:auto"><table><tr>'
                   '<td style="white-space:nowrap">' + "a wide unbreakable cell " * 40 +
                   "</td></tr></table></div></body></html>")
    measured = check_html(bad)
    assert measured["broken"] == 1 and measured["page_width"] > 1280 and not measured["ok"]
    assert measured["wide_tables"] == 1, measured
