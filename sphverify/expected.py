"""What each method is expected to achieve on each scene: its pass criterion (a
:class:`Band`) and the resolutions a sweep of it runs, in one table beside the scenes.

A scene states physics only (:mod:`sphverify.scene`); what a method should do on it, which
may depend on the method's options (particles placed on a lattice or not, the surface law
where it is evaluated), is declared here, by the case modules (:mod:`sphverify.cases`) with
:func:`register_expectation`, and by installed packages for their own methods
(:func:`sphverify.catalogue.expectation` joins them).

Examples
--------
>>> from sphverify.catalogue import expectation, make_scene
>>> expected = expectation(make_scene("slab-robin"))
>>> expected.band("skfem").order, expected.sweep_resolutions("skfem")
(2.0, (8, 16, 32, 64))
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Mapping

from sphverify.scene import Scene

__all__ = ["Band", "Expectation", "EXPECTATIONS", "register_expectation", "expectation_of"]


@dataclass(frozen=True)
class Band:
    """Pass criterion of one method on one scene.

    A run set passes when the fitted observed order (of norm ``norm``) and the local order
    of its finest pair of resolutions (the asymptotic range) both lie within ``order +- tol``
    and the error at the finest resolution is below ``max_error``
    (:func:`sphverify.verify.check_band`). ``order=None`` means only the error bound is
    checked (a method not expected to converge at a fixed rate, e.g. on disordered
    particles), at every resolution from ``from_resolution`` on (the finest alone when
    None); ``max_error=inf`` means only the order.
    """

    order: float | None
    tol: float = 0.2
    max_error: float = math.inf
    norm: str = "l2"
    reason: str = ""
    from_resolution: int | None = None


@dataclass(frozen=True)
class Expectation:
    """What the methods of one scene are expected to achieve.

    Attributes
    ----------
    bands : pass criteria per method: a :class:`Band`, or ``options -> Band`` where the
        criterion depends on the method's options (particle placement, say).
    resolutions, quick_resolutions : the sweep the report runs (full and ``--quick``).
    method_resolutions : ``method -> (full, quick)`` sweeps for methods whose resolution
        means something else (SPH particles per radius against grid cells, say), or
        ``options -> (full, quick)`` where they depend on the method's options.
    """

    bands: Mapping[str, Band | Callable[[Mapping[str, Any]], Band]] = \
        field(default_factory=dict)
    resolutions: tuple[int, ...] = ()
    quick_resolutions: tuple[int, ...] = ()
    method_resolutions: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        for name in ("bands", "method_resolutions"):
            object.__setattr__(self, name, MappingProxyType(dict(getattr(self, name))))

    def band(self, method: str, options: Mapping[str, Any] | None = None) -> Band | None:
        """The pass criterion of ``method`` run with (resolved) ``options``; None if none."""
        band = self.bands.get(method)
        return band(options or {}) if callable(band) else band

    def sweep_resolutions(self, method: str, quick: bool = False,
                          options: Mapping[str, Any] | None = None) -> tuple[int, ...]:
        """The resolutions a sweep of ``method`` runs (the quick ones with ``quick``)."""
        if method in self.method_resolutions:
            plan = self.method_resolutions[method]
            full, short = plan(options or {}) if callable(plan) else plan
            return short if quick else full
        return self.quick_resolutions if quick else self.resolutions

    def check(self, scene: Scene) -> "Expectation":
        """``self``, checked against ``scene``: a band on an inner-region norm needs the
        scene's ``inner_radius``."""
        for method, band in self.bands.items():
            if (isinstance(band, Band) and band.norm.endswith("_inner")
                    and scene.inner_radius is None):
                raise ValueError(f"scene {scene.name!r}: the band of {method!r} is on "
                                 f"{band.norm!r}, which needs an inner_radius")
        return self


#: scene name -> ``expected(scene) -> Expectation`` (the built-in scenes', from sphverify.cases)
EXPECTATIONS: dict[str, Callable[[Scene], Expectation]] = {}


def register_expectation(name: str):
    """Decorator registering ``expected(scene) -> Expectation`` for the scene ``name``."""

    def decorate(expected):
        if name in EXPECTATIONS:
            raise ValueError(f"the expectation of scene {name!r} is registered twice")
        EXPECTATIONS[name] = expected
        return expected

    return decorate


def expectation_of(scene: Scene) -> Expectation:
    """The built-in methods' expectation on ``scene`` (none registered: an empty one)."""
    expected = EXPECTATIONS.get(scene.name)
    return Expectation() if expected is None else expected(scene).check(scene)
