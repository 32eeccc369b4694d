"""The report's stellar section (:mod:`sphverify.report.stellar`): each figure's data written
beside it (STEM.csv, one row per point drawn) and linked next to it."""

import csv
import math
import re

import numpy as np
import pytest

from sphverify.report import stellar

#: each figure's stem and the header of its data
COLUMNS = {"stellar_lane_emden": ["series", "xi", "theta"],
           "stellar_xi1_tolerance": ["series", "integrator rtol", "|xi1 - reference|"],
           "stellar_radiative_profiles": ["series", "r / R", "value / max"],
           "stellar_gradients": ["series", "r / R", "dlnT/dlnP"]}


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    outdir = tmp_path_factory.mktemp("fig")
    return outdir, stellar.stellar_section(outdir)


def _rows(path):
    with open(path, newline="") as handle:
        return list(csv.reader(handle))


def test_each_figure_has_its_data_beside_it_linked_next_to_it(section):
    outdir, markdown = section
    figures = re.findall(r"!\[[^]]*\]\(([^)]+)\.png\)( \[data\]\(([^)/]+)\.csv\))?",
                         markdown)
    assert sorted(stem for stem, _, _ in figures) == sorted(COLUMNS)
    assert all(data == stem for stem, _, data in figures)
    for stem, columns in COLUMNS.items():
        assert (outdir / f"{stem}.png").exists()
        assert _rows(outdir / f"{stem}.csv")[0] == columns


def test_the_lane_emden_data_is_the_curves_drawn(section):
    outdir, _ = section
    rows = _rows(outdir / "stellar_lane_emden.csv")[1:]
    labels = ["n = 0", "n = 1", "n = 1.5", "n = 3", "n = 4", "n = 5 (no surface)"]
    assert [row[0] for row in rows] == [label for label in labels for _ in range(300)]
    n1 = np.array([row[1:] for row in rows if row[0] == "n = 1"], dtype=float)
    np.testing.assert_array_equal(n1[:, 0], np.linspace(0, stellar._polytrope(1.0).xi1, 300))
    np.testing.assert_array_equal(n1[:, 1], stellar._theta_curve(1.0, n1[-1, 0]))
    # theta is DOP853's dense output at rtol 1e-13, atol 1e-16 (lane_emden in
    # sphverify/stellar/lane_emden.py), some 60 steps to xi1 for n = 1: their local errors
    # sum to below 1e-11, and the CSV holds every digit (repr); 1e-10 is the bound
    # tests/test_stellar.py::test_theta_matches_closed_form holds theta to
    np.testing.assert_allclose(n1[1:, 1], np.sin(n1[1:, 0]) / n1[1:, 0], rtol=0, atol=1e-10)


def test_the_tolerance_study_writes_each_error_the_table_holds(section):
    outdir, _ = section
    rows = _rows(outdir / "stellar_xi1_tolerance.csv")[1:]
    # rtol 1e-3 .. 1e-13, n = 3 short of its reference run at 1e-13
    counts = {label: sum(row[0] == label for row in rows) for label, *_ in rows}
    assert counts == {"n = 0 (vs closed form)": 11, "n = 1 (vs closed form)": 11,
                      "n = 3 (vs rtol 1e-13)": 10}
    n1 = [(float(x), float(y)) for label, x, y in rows if label == "n = 1 (vs closed form)"]
    assert n1[0] == (1e-3, abs(stellar._polytrope(1.0, rtol=1e-3).xi1 - math.pi))


def test_the_star_figures_write_one_row_per_point(section):
    outdir, _ = section
    profiles = {}
    for label, r, value in _rows(outdir / "stellar_radiative_profiles.csv")[1:]:
        profiles.setdefault(label, []).append((float(r), float(value)))
    profiles = {label: np.array(points) for label, points in profiles.items()}
    assert list(profiles) == ["rho / max", "P / max", "T / max", "m / max", "L / max"]
    r = profiles["T / max"][:, 0]
    assert r[0] == 0.0 and r[-1] == pytest.approx(1.0) and len(r) > 100
    for points in profiles.values():
        np.testing.assert_array_equal(points[:, 0], r)  # the star's radii, each profile
        assert np.max(points[:, 1]) == 1.0
    # grad_rad as drawn: to the last point but one, each star on its radii
    gradients = _rows(outdir / "stellar_gradients.csv")[1:]
    default = np.array([row[1:] for row in gradients if row[0] == "grad_rad, default"],
                       dtype=float)
    np.testing.assert_array_equal(default[:, 0], r[:-1])
    assert {row[0] for row in gradients} == {"grad_rad, default", "grad_rad, nu = 18"}
