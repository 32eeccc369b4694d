"""Assertions for users' own test suites: a method converges at its order on a scene, or
matches the scene's exact solution (or reference) within a bound.

Failures raise ``AssertionError`` with the table of N, error and local order, so a failing
test shows what was measured::

    from sphverify.testing import assert_converges

    def test_my_solver_is_second_order_on_the_slab():
        # O(dx^2): mirror particles extrapolate linearly across the wall
        assert_converges("slab-robin", "heatsph", [10, 20, 40], order=2.0, tol=0.3)
"""

from __future__ import annotations

import math
import numbers
from typing import Any, Mapping, Sequence

import numpy as np

from sphverify.methods import resolve_options, solve
from sphverify.scene import Scene
from sphverify.catalogue import expectation, make_scene
from sphverify.sweep import record_of, reference_for
from sphverify.verify import check_band, fit_order

__all__ = ["convergence_table", "measure", "assert_converges", "assert_matches_reference",
           "assert_in_band"]


def _scene(scene: Scene | str, overrides: Mapping[str, Any] | None) -> Scene:
    if isinstance(scene, Scene):
        if overrides:
            raise ValueError("overrides apply to a scene given by name, not to a built Scene")
        return scene
    return make_scene(scene, overrides)


#: the relative error norms of a run (:func:`sphverify.verify.norms.relative_errors`)
NORMS = ("l1", "l2", "linf")


def _resolutions(resolutions) -> list[int]:
    values = ([resolutions] if isinstance(resolutions, numbers.Integral)
              else list(resolutions))
    if not values or any(isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 2
                         for n in values):
        raise ValueError(f"resolutions must be integers >= 2, got {resolutions!r}")
    return sorted({int(n) for n in values})


def measure(scene: Scene | str, method: str, resolutions, options=None, *, norm: str = "l2",
            overrides=None) -> tuple[list[int], list[float]]:
    """The resolutions (sorted) and the relative ``norm`` error (one of :data:`NORMS`) of
    ``method`` at each, against the scene's exact solution or its reference run."""
    if norm not in NORMS:
        raise ValueError(f"unknown norm {norm!r}; known norms: {', '.join(NORMS)}")
    scene = _scene(scene, overrides)
    ns = _resolutions(resolutions)
    reference = None
    errors = []
    for n in ns:
        solution = solve(scene, method, n, options)  # first: bad options fail before a reference
        if reference is None:
            reference = reference_for(scene)
        errors.append(record_of(solution, scene, reference)["errors"][norm])
    return ns, errors


def convergence_table(resolutions: Sequence[int], errors: Sequence[float]) -> str:
    """A plain-text table of N, error and the local order log(e_prev/e)/log(N/N_prev).

    >>> print(convergence_table([10, 20], [4e-2, 1e-2]))
           N      error  order
          10  4.000e-02      -
          20  1.000e-02   2.00
    """
    lines = [f"{'N':>8} {'error':>10} {'order':>6}"]
    for k, (n, e) in enumerate(zip(resolutions, errors)):
        order = "-"
        if k and e > 0 and errors[k - 1] > 0:
            order = f"{math.log(errors[k - 1] / e) / math.log(n / resolutions[k - 1]):.2f}"
        lines.append(f"{n:>8} {e:>10.3e} {order:>6}")
    return "\n".join(lines)


def assert_converges(scene: Scene | str, method: str, resolutions, order: float, tol: float,
                     options=None, *, norm: str = "l2", max_error: float | None = None,
                     overrides=None) -> float:
    """Assert that ``method``'s ``norm`` error on ``scene`` falls as N^-order: the
    least-squares order over ``resolutions`` lies within ``order +- tol`` (and the finest
    error is at most ``max_error`` when given). Returns the fitted order."""
    if not tol >= 0:
        raise ValueError(f"tol must be non-negative, got {tol!r}")
    ns, errors = measure(scene, method, resolutions, options, norm=norm, overrides=overrides)
    if len(ns) < 2:
        raise ValueError(f"an order needs at least two resolutions, got {ns}")
    nonfinite = [n for n, e in zip(ns, errors) if not np.isfinite(e)]
    if nonfinite:
        raise AssertionError(f"{method} on {_name(scene)}: the {norm} error is not finite "
                             f"(NaN or inf) at N = {nonfinite}\n" + convergence_table(ns, errors))
    if not all(e > 0 for e in errors):
        raise AssertionError(f"{method} on {_name(scene)}: a zero error has no order\n"
                             + convergence_table(ns, errors))
    fitted = fit_order(ns, errors).order
    problems = []
    if not abs(fitted - order) <= tol:
        problems.append(f"fitted {norm} order {fitted:.2f} is outside {order:g} +- {tol:g}")
    if max_error is not None and not errors[-1] <= max_error:
        problems.append(f"finest error {errors[-1]:.3e} exceeds {max_error:.3e}")
    if problems:
        raise AssertionError(f"{method} on {_name(scene)}: " + "; ".join(problems) + "\n"
                             + convergence_table(ns, errors))
    return fitted


def assert_matches_reference(scene: Scene | str, method: str, resolutions, max_error: float,
                             options=None, *, norm: str = "l2", overrides=None) -> list[float]:
    """Assert that ``method``'s ``norm`` error on ``scene`` against the exact solution (or the
    scene's reference run) is at most ``max_error`` at every one of ``resolutions`` (an int
    or a sequence). Returns the errors."""
    if not max_error > 0:
        raise ValueError(f"max_error must be positive, got {max_error!r}")
    ns, errors = measure(scene, method, resolutions, options, norm=norm, overrides=overrides)
    bad = [n for n, e in zip(ns, errors) if not (np.isfinite(e) and e <= max_error)]
    if bad:
        raise AssertionError(f"{method} on {_name(scene)}: {norm} error above {max_error:.3e} "
                             f"at N = {bad}\n" + convergence_table(ns, errors))
    return errors


def assert_in_band(scene: Scene | str, method: str, options=None, *, quick: bool = False,
                   overrides=None) -> float:
    """Assert that ``method`` passes the band the scene states for it (for a third-party
    method, the band its package declares): the fitted order within the band and the finest
    error below its bound, over the method's sweep resolutions on that scene (the quick ones
    with ``quick``). Returns the fitted order."""
    scene = _scene(scene, overrides)
    resolved = resolve_options(scene, method, options)
    band = expectation(scene).band(method, resolved)
    if band is None:
        raise ValueError(f"scene {scene.name!r} states no band for method {method!r}")
    ns, errors = measure(scene, method, expectation(scene).sweep_resolutions(method, quick, resolved),
                         options, norm=band.norm)
    verdict = check_band(band, ns, errors)
    if not verdict.passed:
        raise AssertionError(f"{method} on {scene.name}: {verdict.why} ({band.reason})\n"
                             + convergence_table(ns, errors))
    return verdict.order


def _name(scene: Scene | str) -> str:
    return scene.name if isinstance(scene, Scene) else scene
