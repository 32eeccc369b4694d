"""The methods: adapters from a Scene to the libraries, and their registry.

A run is a scene, a method, the method's options and a resolution::

    Scene -> solve(scene, method, resolution, options) -> Solution

This package is the only place that knows both a :class:`~sphverify.scene.Scene` and a solver
library (:mod:`sphverify.sph`, :mod:`sphverify.grid`, :mod:`sphverify.exact`,
:mod:`sphverify.stellar`); the libraries take arrays and plain parameters. One module per method
family registers its methods with :func:`register_method`. A method's options (an SPH kernel,
h/spacing, integrator, ...) are the method's, not the scene's: the scene states physics.

Adapter modules are imported on first use of one of their methods, so that solving a grid
reference never imports numba; the table below is explicit, and a module missing from it
fails loudly. Methods of other installed packages come in through the entry-point group
``sphverify.methods`` (:mod:`sphverify.methods.plugins`; the contract is in docs/own-method.md).

Examples
--------
>>> from sphverify.catalogue import make_scene
>>> from sphverify.methods import solve
>>> sol = solve(make_scene("slab-robin"), "exact", 8)
>>> sol.method, sol.resolution, sol.x.shape
('exact', 8, (8,))
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field, fields, replace
from types import MappingProxyType
from typing import Any, Callable, Mapping

from sphverify.methods.options import Option, OptionTable
from sphverify.expected import Band
from sphverify.scene import Scene, coerce
from sphverify.solution import Solution, malformed

__all__ = ["Method", "METHODS", "Option", "OptionTable", "register_method", "method_names",
           "get_method", "option_table", "resolve_options", "solve"]

#: method name -> the adapter module that registers it (imported on first use)
ADAPTERS = {
    "exact": "sphverify.methods.exact",
    "fipy": "sphverify.methods.grid",
    "fipy-naive": "sphverify.methods.grid",
    "skfem": "sphverify.methods.grid",
    "skfem-p2": "sphverify.methods.grid",
    "ode": "sphverify.methods.ode",
    "sph": "sphverify.methods.sph",
}

Options = Mapping[str, Any]


def _no_options(scene: Scene) -> Options:
    return {}


def _accept(scene: Scene, options: dict) -> dict:
    return options


@dataclass(frozen=True)
class Method:
    """A registered method.

    Attributes
    ----------
    name : registered name.
    solve : ``solve(scene, resolution, options) -> Solution``; ``options`` are resolved.
    defaults : ``defaults(scene) -> options``, the method's options on that scene with their
        defaults (which options apply can depend on the scene's kind); derived from
        ``table`` where the method declares one.
    table : ``table(scene) -> OptionTable``, the declaration of the method's options on that
        scene (type, default, valid values, when each applies, help), or None for a method
        that gives ``defaults`` alone (a third-party method, say).
    check : ``check(scene, options) -> options``, validating typed options and resolving
        derived ones (``"auto"`` choices); raises ``ValueError`` naming the bad value.
    scenes : the registered scenes a third-party method applies to (a built-in method is
        listed by the scenes themselves, in ``Scene.methods``).
    bands : scene name -> its pass criterion (:class:`~sphverify.expected.Band`) for this
        method, for the scenes in ``scenes`` that have one.
    resolutions : scene name -> ``(full, quick)`` sweep resolutions of this method, for the
        scenes in ``scenes``; others use the scene's own sweep.
    package : the distribution that provides a third-party method (``None`` for built-ins).
    resolution : what its resolution counts, in words (axis labels and tables).
    """

    name: str
    solve: Callable[[Scene, int, Options], Solution]
    defaults: Callable[[Scene], Options] = _no_options
    check: Callable[[Scene, dict], dict] = _accept
    scenes: tuple[str, ...] = ()
    # read-only views (see __post_init__), left out of the hash: a mapping has none
    bands: Mapping[str, Band] = field(default_factory=dict, hash=False)
    resolutions: Mapping[str, tuple[tuple[int, ...], tuple[int, ...]]] = \
        field(default_factory=dict, hash=False)
    package: str | None = None
    table: Callable[[Scene], OptionTable] | None = None
    resolution: str = "resolution N"

    def __post_init__(self):
        # frozen in spirit too: the tables are read-only copies, a list of scenes a tuple
        if isinstance(self.scenes, list):
            object.__setattr__(self, "scenes", tuple(self.scenes))
        for name in ("bands", "resolutions"):
            value = getattr(self, name)
            if isinstance(value, Mapping):
                object.__setattr__(self, name, MappingProxyType(dict(value)))

    def __reduce__(self):
        # a mapping proxy does not pickle: rebuild from plain dicts
        return (_rebuild_method, ({f.name: getattr(self, f.name) for f in fields(self)}
                                  | {"bands": dict(self.bands),
                                     "resolutions": dict(self.resolutions)},))


def _rebuild_method(values: dict) -> Method:
    return Method(**values)


METHODS: dict[str, Method] = {}


def register_method(name: str, *, table: Callable[[Scene], OptionTable] | None = None,
                    defaults: Callable[[Scene], Options] = _no_options,
                    check: Callable[[Scene, dict], dict] = _accept,
                    resolution: str = "resolution N"):
    """Decorator registering ``solve(scene, resolution, options) -> Solution`` as ``name``,
    with its options declared by ``table(scene)`` (or only their ``defaults(scene)``);
    ``resolution`` says what its resolution counts."""

    def decorate(solver):
        if name in METHODS:
            raise ValueError(f"method {name!r} is registered twice")
        if table is not None:
            METHODS[name] = Method(name, solver, lambda scene: table(scene).defaults(), check,
                                   table=table, resolution=resolution)
        else:
            METHODS[name] = Method(name, solver, defaults, check, resolution=resolution)
        return solver

    return decorate


def method_names() -> list[str]:
    """The built-in methods and those of installed packages (entry points that loaded)."""
    from sphverify.methods.plugins import plugin_methods

    return sorted(set(ADAPTERS) | set(plugin_methods()))


def get_method(name: str) -> Method:
    """The registered method ``name``, importing its adapter module on first use."""
    if name not in ADAPTERS:
        from sphverify.methods.plugins import plugin_methods

        if name in plugin_methods():
            return plugin_methods()[name]
        raise ValueError(f"unknown method {name!r}; known methods: {', '.join(method_names())}")
    if name not in METHODS:
        importlib.import_module(ADAPTERS[name])
        if name not in METHODS:
            raise RuntimeError(f"{ADAPTERS[name]} did not register method {name!r}")
    return METHODS[name]


def _applies(scene: Scene, method: str) -> None:
    if method not in scene.methods:
        raise ValueError(
            f"method {method!r} does not apply to scene {scene.name!r}; "
            f"its methods are: {', '.join(scene.methods)}"
        )


def option_table(scene: Scene, method: str) -> OptionTable | None:
    """The declaration of ``method``'s options on ``scene``, or None for a method that gives
    its defaults alone."""
    spec = get_method(method)
    _applies(scene, method)
    return spec.table(scene) if spec.table is not None else None


def resolve_options(scene: Scene, method: str, options: Options | None = None) -> dict:
    """``options`` merged into the method's defaults for ``scene``, typed and validated: the
    options the chosen set-up reads, which are a run's record and store key.

    Unknown keys, ill-typed or out-of-range values, and an option set where it does not
    apply (``cfl`` with an implicit integrator, say) raise ``ValueError`` naming them.
    """
    return _resolve(scene, method, options)[0]


def _resolve(scene: Scene, method: str, options: Options | None) -> tuple[dict, dict]:
    """The options of a run's record (:func:`resolve_options`), and those its solver is given:
    every option, those the set-up does not read at their defaults, and the display-only
    options given (a progress bar), which reach the solver but not the record or the key."""
    spec = get_method(method)
    table = option_table(scene, method)
    owner = f"method {method!r}"
    if table is not None:
        parsed = table.resolve(f"{owner} on scene {scene.name!r}", options)
        shown = {key: parsed[key] for key in (options or {}) if not table[key].shapes_result}
        resolved = spec.check(scene, parsed)
        table.refuse_inapplicable(owner, resolved)
        record = table.applicable(resolved)
        return record, {**table.defaults(), **record, **shown}
    defaults = spec.defaults(scene)
    resolved = dict(defaults)
    for key, value in (options or {}).items():
        if key not in defaults:
            known = ", ".join(sorted(defaults)) or "none"
            raise ValueError(f"method {method!r} has no option {key!r} on scene "
                             f"{scene.name!r}; its options are: {known}")
        resolved[key] = coerce(owner, key, value, defaults[key])
    record = spec.check(scene, resolved)
    return record, {**defaults, **record}


def solve(scene: Scene, method: str, resolution: int, options: Options | None = None) -> Solution:
    """Solve ``scene`` with ``method`` at ``resolution`` (particles, cells or elements)."""
    spec = get_method(method)
    resolved, given = _resolve(scene, method, options)
    if isinstance(resolution, bool) or not isinstance(resolution, int) or resolution < 2:
        raise ValueError(f"resolution must be an integer >= 2, got {resolution!r}")
    solution = spec.solve(scene, resolution, MappingProxyType(given))
    problem = malformed(solution, scene.name, method, resolution, scene.field)
    if problem:
        source = f" (from package {spec.package})" if spec.package else ""
        raise ValueError(f"method {method!r}{source} returned a malformed Solution for scene "
                         f"{scene.name!r} at resolution {resolution}: {problem}")
    return replace(solution, options=dict(resolved))
