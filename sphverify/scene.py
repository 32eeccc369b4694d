"""Declarative verification cases (scenes) and their registry.

A scene says what is solved: the geometry, the material laws, the boundary, the initial state,
the end time, which physics terms are switched on and what the answer is checked against. It
says nothing about how a method solves it: a method's options (an SPH kernel, h/spacing,
integrator) travel beside the scene (:func:`sphverify.methods.solve`). Scenes are registered
by name with their default parameters (:mod:`sphverify.cases`);
:func:`sphverify.catalogue.make_scene` resolves user overrides (typed, validated) into a frozen
:class:`Scene`. This module imports no other part of the package.

What each method is expected to achieve on a scene is not part of it
(:mod:`sphverify.expected`).

>>> Scene("demo", "slab", {"L": 1.0}, ("conduction",), 0.1, None, ("exact",)).has("conduction")
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from dataclasses import field as _field
from types import MappingProxyType
from typing import Any, Callable, Mapping

import numpy as np

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "Scene",
    "SceneSpec",
    "SCENES",
    "register_scene",
    "choice",
    "coerce",
    "positive",
    "non_negative",
]


@dataclass(frozen=True)
class Scene:
    """One fully resolved verification case.

    Attributes
    ----------
    name : registered name, e.g. ``"bar-steady"``.
    kind : what solvers dispatch on (``"bar"``, ``"slab"``, ``"sphere"``, ...).
    params : every resolved parameter (defaults merged with overrides), read-only.
    terms : physics terms switched on; a term not named here is never computed.
    t_end : end time; ``math.inf`` marks a steady problem.
    exact : ``exact(x, t) -> T`` or None when the scene has no closed form.
    methods : names of the methods that can solve this scene.
    reference : method whose finest run stands in for ``exact`` when it is None.
    field : the field that errors are measured on (``"T"`` for diffusion scenes).
    quick_params : overrides the quick report applies (fewer time steps, say); a quick
        run's verdict is then indicative only.
    extent : length of the domain ``[0, extent]`` the ``exact`` method samples, when the
        scene has no ``L`` or ``R`` parameter.
    reference_resolution : resolution of the reference run (four times the sweep's finest
        when None).
    inner_radius : when set, errors are also measured over the points with
        ``|x| < inner_radius`` alone (norms ``l1_inner``, ``l2_inner``, ``linf_inner``), so a
        band can judge the region a method claims to model (the SPH star's inner half).
    """

    name: str
    kind: str
    params: Mapping[str, Any]
    terms: tuple[str, ...]
    t_end: float
    exact: Callable[[np.ndarray, float], np.ndarray] | None
    methods: tuple[str, ...]
    reference: str | None = None
    field: str = "T"
    description: str = ""
    quick_params: Mapping[str, Any] = _field(default_factory=dict)
    extent: float | None = None
    reference_resolution: int | None = None
    inner_radius: float | None = None

    def __post_init__(self):
        if self.inner_radius is not None and not (math.isfinite(self.inner_radius)
                                                  and self.inner_radius > 0):
            raise ValueError(f"scene {self.name!r}: inner_radius must be positive and finite, "
                             f"got {self.inner_radius!r}")

    @property
    def steady(self) -> bool:
        return math.isinf(self.t_end)

    @property
    def domain(self) -> tuple[float, bool]:
        """The domain ``[0, extent]`` and whether it is radial (a ball of that radius): the
        scene's own ``extent`` (planar), ``R`` for the radial kinds (``sphere``,
        ``spherical``), else ``L`` (1 when the scene has none)."""
        if self.extent is not None:
            return self.extent, False
        if self.kind in ("sphere", "spherical"):
            return self.params["R"], True
        return self.params.get("L", 1.0), False

    def has(self, term: str) -> bool:
        """Whether physics term ``term`` is switched on."""
        return term in self.terms


@dataclass(frozen=True)
class SceneSpec:
    name: str
    defaults: Mapping[str, Any]
    build: Callable[[Mapping[str, Any]], Scene]
    description: str


SCENES: dict[str, SceneSpec] = {}


def register_scene(name: str, defaults: Mapping[str, Any], description: str = ""):
    """Decorator registering ``build(params) -> Scene`` under ``name`` with its defaults."""

    def decorate(build):
        if name in SCENES:
            raise ValueError(f"scene {name!r} is registered twice")
        SCENES[name] = SceneSpec(name, MappingProxyType(dict(defaults)), build,
                                 description or (build.__doc__ or "").strip().splitlines()[0])
        return build

    return decorate


def coerce(owner: str, key: str, value: Any, default: Any) -> Any:
    """Convert ``value`` to the type of ``default``; strings (from the CLI or TOML) are parsed.

    ``owner`` names what the parameter belongs to in error messages (\"scene 'bar-steady'\",
    \"method 'sph'\").

    >>> coerce(\"scene 'x'\", \"n\", \"12\", 1)
    12
    """
    kind = type(default)
    if isinstance(value, str) and kind is not str:
        text = value.strip()
        try:
            if kind is bool:
                if text.lower() not in ("true", "false", "1", "0", "yes", "no"):
                    raise ValueError(text)
                return text.lower() in ("true", "1", "yes")
            if kind is int:
                value = int(text)
            elif kind is float:
                value = float(text)  # checked for finiteness below
        except ValueError:
            raise ValueError(
                f"{owner}: parameter {key!r} expects {kind.__name__}, got {value!r}"
            ) from None
    if kind is str and isinstance(value, (int, float)) and not isinstance(value, bool):
        value = str(value)  # a choice that may also be a number (``"auto"`` or 0.1)
    elif kind is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        value = float(value)
    elif kind is int and isinstance(value, float) and value.is_integer():
        value = int(value)
    if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
        raise ValueError(
            f"{owner}: parameter {key!r} expects {kind.__name__}, got {value!r}"
        )
    if kind is float and not math.isfinite(value) and not math.isinf(default):
        raise ValueError(f"{owner}: parameter {key!r} must be finite, got {value!r}")
    return value


# -- validation helpers used by scene builders ---------------------------------------------

def choice(params: Mapping[str, Any], key: str, options: tuple[str, ...]) -> str:
    value = params[key]
    if value not in options:
        raise ValueError(f"parameter {key!r} must be one of {options}, got {value!r}")
    return value


def positive(params: Mapping[str, Any], *keys: str) -> None:
    for key in keys:
        value = params[key]
        if not (value > 0) or not math.isfinite(value):
            raise ValueError(f"parameter {key!r} must be positive and finite, got {value!r}")


def non_negative(params: Mapping[str, Any], *keys: str) -> None:
    for key in keys:
        value = params[key]
        if not (value >= 0) or not math.isfinite(value):
            raise ValueError(f"parameter {key!r} must be non-negative and finite, got {value!r}")
