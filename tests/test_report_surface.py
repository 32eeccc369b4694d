"""The report's free-surface section (:mod:`sphverify.report.surface`), built once at the quick
resolutions: each figure's data written beside it (STEM.csv, one row per point drawn) and
linked next to it."""

import csv
import re

import numpy as np
import pytest

from sphverify.report import surface
from sphverify.sph.surface import SURFACE_FORMS

#: each figure's stem and the header of its data
COLUMNS = {"surface_normals": ["series", "x", "y", "-n_x", "-n_y", "q"],
           "surface_luminosity": ["series", "particles per radius n",
                                  "|L / 4 pi R^2 sigma T^4 - 1|"],
           "surface_profiles": ["series", "x or r", "T"]}


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    outdir = tmp_path_factory.mktemp("fig")
    return outdir, surface.surface_section(outdir, quick=True)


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


def test_the_normals_data_is_an_arrow_a_row(section):
    outdir, _ = section
    rows = _rows(outdir / "surface_normals.csv")[1:]
    assert {row[0] for row in rows} == {"ball n = 8, |z| < h"}
    drawn = surface._normal_slice(8)
    np.testing.assert_array_equal(np.array([row[1:] for row in rows], dtype=float),
                                  np.column_stack([drawn[k] for k in "xyuvq"]))


def test_the_luminosity_and_profile_data_hold_each_series_drawn(section):
    outdir, _ = section
    rows = _rows(outdir / "surface_luminosity.csv")[1:]
    labels = [f"{form}, {calibration}" for form in SURFACE_FORMS
              for calibration in ("paper's calibration", "lattice + curvature")]
    assert [row[0] for row in rows] == [label for label in labels for _ in (6, 8)]
    assert [float(row[1]) for row in rows] == [6.0, 8.0] * len(labels)
    assert all(float(row[2]) >= 0 for row in rows)
    # the five panels in one file, each series named by its scene (the quick path: finest n
    # 50 on a slab, 7 on a sphere; P1 skfem for skfem-p2)
    series = {row[0] for row in _rows(outdir / "surface_profiles.csv")[1:]}
    assert series == {f"{name}: {kind}" for name, ref in surface.PROFILE_SCENES.items()
                      for kind in ("sph n=50" if name.startswith("slab") else "sph n=7",
                                   "skfem" if ref == "skfem-p2" else ref)}
