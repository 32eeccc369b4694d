"""Shared helpers of the grid tests: runs by scene name, and references as functions."""

from scipy.interpolate import CubicSpline

from sphverify.methods import solve
from sphverify.catalogue import make_scene
from sphverify.verify import errors_against, fit_order


def relative_l2(solution, reference) -> float:
    """Volume-weighted relative L2 error of ``solution.T`` against ``reference(x)``."""
    return errors_against(solution, exact=lambda x, t: reference(x))["l2"]


def as_function(solution):
    """A reference solution as a function of x: a cubic spline through its samples, whose
    interpolation error (h^4 of a run 8 or more times finer) is far below the errors tested."""
    spline = CubicSpline(solution.x, solution.T)
    return lambda x: spline(x.clip(solution.x[0], solution.x[-1]))


def observed_order(resolutions, errors) -> float:
    """The least-squares observed order of ``errors`` against ``resolutions``."""
    return fit_order(resolutions, errors).order


def run(scene_name, method, resolution, **settings):
    """A run of ``method``; each of ``settings`` is a grid time option
    (:data:`sphverify.methods.grid.TIME_OPTIONS`) or a scene parameter."""
    from sphverify.methods.grid import TIME_OPTIONS

    time_keys = set(next(iter(TIME_OPTIONS.values())))
    options = {k: v for k, v in settings.items() if k in time_keys}
    overrides = {k: v for k, v in settings.items() if k not in time_keys}
    return solve(make_scene(scene_name, overrides), method, resolution, options)
