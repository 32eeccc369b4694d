"""The report's figures (sphverify/report/figures.py): a zero error has no place on a log
axis, so it is left out and said, never drawn as an empty plot."""

import warnings

import numpy as np

from sphverify.report import figures


def test_zero_and_non_finite_errors_are_left_off_a_log_axis():
    x, e, dropped = figures._positive([10, 20, 40, 80], [1e-2, 0.0, np.nan, 1e-3])
    assert list(x) == [10, 80] and list(e) == [1e-2, 1e-3] and dropped == 2


def test_a_series_of_zero_errors_draws_a_note_not_an_empty_log_plot(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")    # matplotlib warns when a log axis gets zeros
        for draw in (figures.convergence_figure, figures.cost_figure):
            path = tmp_path / f"{draw.__name__}.png"
            draw(path, "exact to round-off", [("sph", [10, 20, 40], [0.0, 0.0, 0.0])])
            assert path.stat().st_size > 0


def test_each_figure_writes_its_data_beside_it(tmp_path):
    # every point, the ones a log axis cannot draw included, as series, x, y rows
    import csv
    path = figures.convergence_figure(tmp_path / "conv.png", "t",
                                      [("sph", [10, 20], [1e-2, 0.0]), ("fipy", [8], [3e-3])])
    with open(path.with_suffix(".csv")) as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == ["series", "resolution N", "relative L2 error"]
    assert rows[1:] == [["sph", "10.0", "0.01"], ["sph", "20.0", "0.0"], ["fipy", "8.0", "0.003"]]
    history = figures.history_figure(tmp_path / "h.png", "t", [("K", [0.0, 1.0], [None, 2e-3])])
    with open(history.with_suffix(".csv")) as handle:
        assert list(csv.reader(handle))[1:] == [["K", "0.0", "nan"], ["K", "1.0", "0.002"]]
