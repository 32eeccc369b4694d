"""The GCI tables of the grid cases (sphverify.verify.gci, sphverify.report.gci): a row on a
sequence of known order, the words where no order can be observed, the exact functional, and
a small report with a case against a closed form and one against a pinned reference."""

import csv
import math

import numpy as np
import pytest

from sphverify.report.gci import GCI_HEADER, gci_table
from sphverify.verify.gci import exact_volume_mean, gci_row, scene_exact_mean, volume_mean


def _known(resolutions, exact=1.0, c=0.02, p=2.0):
    return [exact + c * (1.0 / n) ** p for n in resolutions]


def test_a_sequence_of_known_order_gives_its_order_and_limit():
    # f = 1 + C h^2, h = 1/N: p = 2, the extrapolated value 1, the asymptotic ratio 1 (it is
    # f_1/f_2, here 1 - 9.4e-6), the coarser three show p = 2 too
    resolutions = [10, 20, 40, 80]
    row = gci_row(resolutions, _known(resolutions), exact=1.0)
    assert row.resolutions == (80, 40, 20) and row.ratio == 2.0 and row.status == ""
    study = row.study
    assert study.order == pytest.approx(2.0, rel=1e-9)
    assert study.extrapolated == pytest.approx(1.0, rel=1e-12)
    assert study.asymptotic == pytest.approx(1.0, rel=1e-4)
    assert study.asymptotic == pytest.approx(row.values[0] / row.values[1], rel=1e-12)
    assert row.coarser_order == pytest.approx(2.0, rel=1e-9)
    # the fine value's error C h^2 lies inside GCI_fine = 1.25 |f2 - f1| / (r^p - 1) / f1
    assert row.true_error == pytest.approx(0.02 / 80**2, rel=1e-6)
    assert row.bounded and study.gci_fine == pytest.approx(1.25 * row.true_error, rel=1e-4)
    header, cells = gci_table([("skfem", row)], "exact")
    assert header == [h.format(target="exact") for h in GCI_HEADER]
    cell = dict(zip(header, cells[0]))
    assert cell["observed p"] == "2.00" and cell["extrapolated ⟨T⟩"] == "1"
    assert cell["GCI_23/(r^p GCI_12)"] == "0.999991" and cell["GCI_fine bounds it"] == "yes"
    assert cell["p, next coarser three"] == "2.00" and cell["N (fine, medium, coarse)"] == "80, 40, 20"


@pytest.mark.parametrize("p, ratio", [(1.0, 2.0), (3.0, 1.5)])
def test_other_orders_and_ratios(p, ratio):
    resolutions = [round(12 * ratio**k) for k in range(3)]  # 12, 24, 48 or 12, 18, 27
    row = gci_row(resolutions, _known(resolutions, exact=0.7, c=-0.3, p=p), exact=0.7)
    assert row.ratio == pytest.approx(ratio)
    assert row.study.order == pytest.approx(p, rel=1e-9)
    assert row.study.extrapolated == pytest.approx(0.7, rel=1e-12)
    assert row.coarser_order is None  # three resolutions only


@pytest.mark.parametrize("values, words", [
    ([1.0 + 1e-3, 1.0 - 1e-3, 1.0 + 2e-3], "oscillatory"),
    ([0.5, 0.5, 0.5], "stalled"),
    ([0.5, 0.5 * (1 + 1e-15), 0.5 * (1 - 1e-15)], "stalled"),  # round-off only
    ([1.0 + 4e-3, 1.0 + 2e-3, 1.0 + 1e-3], "diverging"),  # the differences grow with N
])
def test_no_observable_order_gives_words_not_numbers(values, words):
    resolutions = [40, 20, 10]  # any order: the row sorts them, finest first
    row = gci_row(resolutions, values, exact=1.0)
    assert row.study is None and words in row.status
    header, cells = gci_table([("fipy", row)], "exact")
    cell = dict(zip(header, cells[0]))
    assert words in cell["observed p"]
    for name in ("extrapolated ⟨T⟩", "GCI_fine (%)", "GCI_23/(r^p GCI_12)", "GCI_fine bounds it"):
        assert cell[name] == "-", name
    data = row.as_dict()
    assert data["order"] is None and data["gci_fine"] is None and words in data["status"]


def test_too_few_or_unevenly_refined_resolutions_say_so():
    assert "fewer than three" in gci_row([8, 16], [1.0, 1.1]).status
    uneven = gci_row([10, 20, 30], _known([10, 20, 30]))
    assert uneven.study is None and "ratio not constant" in uneven.status
    # the three finest in one ratio are enough, whatever the coarser ones are
    mixed = gci_row([5, 16, 32, 64], _known([5, 16, 32, 64]))
    assert mixed.ratio == 2.0 and mixed.study.order == pytest.approx(2.0, rel=1e-9)
    assert mixed.coarser_order is None  # 32/16 != 16/5


def test_volume_means_and_exact_functionals():
    assert volume_mean([1.0, 3.0], [3.0, 1.0]) == 1.5
    with pytest.raises(ValueError):
        volume_mean([1.0, 2.0], [1.0, 0.0])
    # T = x^2 on a slab of length 2: 4/3; on a ball of radius 2: 3/5 R^2 = 12/5
    def square(x, t):
        return np.asarray(x) ** 2

    assert exact_volume_mean(square, 0.0, 2.0, False) == pytest.approx(4.0 / 3.0, rel=1e-12)
    assert exact_volume_mean(square, 0.0, 2.0, True) == pytest.approx(12.0 / 5.0, rel=1e-12)
    # the Zel'dovich waves keep their energy (Q = 1 on [0, L] of the full line's half, or
    # the point's in a ball of R = 1): the kink at the front is integrated to 1e-12 too
    from sphverify.catalogue import make_scene

    assert scene_exact_mean(make_scene("zeldovich-planar")) == pytest.approx(0.5, rel=1e-11)
    assert scene_exact_mean(make_scene("zeldovich-spherical")) == pytest.approx(
        3.0 / (4.0 * math.pi), rel=1e-11)
    assert scene_exact_mean(make_scene("slab-radiative")) is None  # no closed form


@pytest.fixture
def small_grid_report(tmp_path, monkeypatch):
    """A report of two grid cases by scikit-fem P1 at 8, 16, 32 elements (seconds): slab-robin
    against its closed form, slab-radiative against its pinned reference."""
    import sphverify.report.figures as figures
    from sphverify.expected import Expectation
    from sphverify.report import build
    from sphverify.report.cases import ReportCase

    def blank_png(fig, path):  # the figures' layout is not tested here
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b"\x89PNG")
        figures.plt.close(fig)
        return path

    monkeypatch.setattr(Expectation, "sweep_resolutions",
                        lambda self, method, quick=False, options=None: [8, 16, 32])
    monkeypatch.setattr(build, "SECTIONS", ())
    monkeypatch.setattr(figures, "_save", blank_png)
    cases = [ReportCase("robin", "Robin slab", "slab-robin", methods=("skfem",)),
             ReportCase("radiative", "Radiative slab", "slab-radiative", methods=("skfem",))]
    build.write_report(tmp_path, quick=True, workers=1, cases=cases, sphere_study=False,
                       star_study=False)
    return tmp_path


def _section(text, title):
    start = text.index(f"### {title}")
    end = text.find("\n### ", start + 1)
    return text[start:] if end < 0 else text[start:end]


def test_the_report_has_a_gci_table_per_grid_case_with_its_data(small_grid_report):
    text = (small_grid_report / "README.md").read_text()
    for title, stem, target in (("Robin slab", "robin", "exact"),
                                ("Radiative slab", "radiative", "reference")):
        section = _section(text, title)
        assert "Grid convergence index" in section and "volume-weighted mean" in section
        assert f"| {target} ⟨T⟩ |" in section
        assert f"[{stem}-gci.csv](fig/{stem}-gci.csv)" in section
        row = next(line for line in section.splitlines() if line.startswith("| `skfem` | 32"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        header = [h.format(target=target) for h in GCI_HEADER]
        cell = dict(zip(header, cells))
        # P1's mean converges at order 2 on both; GCI_fine bounds the true error
        assert float(cell["observed p"]) == pytest.approx(2.0, abs=0.1), cell
        assert cell["GCI_fine bounds it"] == "yes", cell
        with (small_grid_report / "fig" / f"{stem}-gci.csv").open() as handle:
            data = list(csv.DictReader(handle))
        assert [d["method"] for d in data] == ["skfem"]
        assert data[0]["target"] == target and data[0]["status"] == ""
        assert float(data[0]["order"]) == pytest.approx(float(cell["observed p"]), abs=0.006)
        assert float(data[0]["exact"]) == pytest.approx(float(cell[f"{target} ⟨T⟩"]), rel=1e-9)
    html = (small_grid_report / "sections" / "robin-slab.html").read_text()  # the case's page
    assert 'href="../fig/robin-gci.csv"' in html and "⟨T⟩" in html


def test_the_report_names_the_pinned_reference_with_its_settings_and_error(small_grid_report):
    import json

    from sphverify.pinned import pinned_path

    text = (small_grid_report / "README.md").read_text()
    section = _section(text, "Radiative slab")
    data = json.loads(pinned_path("slab-radiative").read_text())
    error = data["estimated_error"]
    assert "the pinned file `references/pinned-slab-radiative.json`" in section
    assert f"method `{data['method']}` at N = {data['resolution']}" in section
    assert f"{data['n_steps']} {data['time_scheme']} steps" in section
    assert "`nonlinear_tol = 1e-10`" in section
    assert f"space {error['space_l2']:.2e}" in section and f"time {error['time_l2']:.2e}" in section
    assert f"luminosity {error['luminosity_gci']:.2e}" in section
    assert "pinned file" not in _section(text, "Robin slab")  # a closed form: no reference
