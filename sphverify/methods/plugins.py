"""Methods of other installed packages, found through the entry-point group ``sphverify.methods``.

A package declares, in its ``pyproject.toml``::

    [project.entry-points."sphverify.methods"]
    my-sph = "my_sph.adapter:METHOD"

where ``METHOD`` is a :class:`sphverify.methods.Method` named ``"my-sph"`` whose ``scenes``
lists the registered scenes it solves (with, optionally, its pass criterion and its sweep
resolutions per scene). Every scene it names then lists it among its methods, so ``sphverify
cases``, ``run``, ``sweep`` and ``report --methods`` use it like a built-in.

Entry points are loaded once, on first need. One that fails to import, names an unknown scene,
or whose ``scenes`` (a tuple or list of names), ``bands`` (each a Band or a callable) or
``resolutions`` (each a pair of non-empty tuples of integers >= 2) are malformed, gives a
:class:`MethodPluginWarning` naming the package and the error and is left out; the other
methods stay usable.

:func:`plugin_source_files` lists the source files a plugin method's runs execute (its
package's), which the results store hashes into the key of each run by it
(:func:`sphverify.store.method_fingerprint`): a change of the plugin's code recomputes.
"""

from __future__ import annotations

import importlib
import numbers
import sys
import warnings
from dataclasses import replace
from functools import lru_cache
from importlib.metadata import entry_points
from pathlib import Path
from typing import Mapping

from sphverify.methods import ADAPTERS, Method

__all__ = ["GROUP", "MethodPluginWarning", "plugin_methods", "reload_plugins", "extend_scene",
           "plugin_source_files"]

GROUP = "sphverify.methods"

_loaded: dict[str, Method] | None = None
#: method name -> the modules its code comes from (the entry point's and its solver's)
_modules: dict[str, tuple[str, ...]] = {}


class MethodPluginWarning(UserWarning):
    """A third-party method that could not be registered."""


def _package(ep) -> str:
    dist = getattr(ep, "dist", None)
    return dist.name if dist is not None else ep.value.split(":")[0].split(".")[0]


def _problem(ep, method) -> str:
    """Why the loaded object cannot be registered under the entry point's name, or ``""``."""
    from sphverify.cases import scene_names

    if not isinstance(method, Method):
        return f"{ep.value} is a {type(method).__name__}, not a sphverify.methods.Method"
    if method.name != ep.name:
        return f"the entry point is named {ep.name!r} but its Method is named {method.name!r}"
    if ep.name in ADAPTERS:
        return f"{ep.name!r} is a built-in method's name"
    if isinstance(method.scenes, str):
        return (f"Method.scenes must be a tuple or list of scene names, got the string "
                f"{method.scenes!r}")
    if (not isinstance(method.scenes, (tuple, list))
            or not all(isinstance(name, str) for name in method.scenes)):
        return f"Method.scenes must be a tuple or list of scene names, got {method.scenes!r}"
    if not method.scenes:
        return "its Method lists no scenes (Method.scenes)"
    shape = _shape_problem(method)
    if shape:
        return shape
    unknown = sorted(set(method.scenes) - set(scene_names()))
    if unknown:
        return f"unknown scenes {unknown}; known scenes: {', '.join(scene_names())}"
    stray = sorted((set(method.bands) | set(method.resolutions)) - set(method.scenes))
    if stray:
        return f"bands or resolutions for scenes not in Method.scenes: {stray}"
    return ""


def _is_resolutions(value) -> bool:
    return (isinstance(value, (tuple, list)) and len(value) > 0
            and all(isinstance(n, numbers.Integral) and not isinstance(n, bool) and n >= 2
                    for n in value))


def _shape_problem(method) -> str:
    """Why ``bands`` or ``resolutions`` do not have the contract's shape, or ``""``."""
    from sphverify.expected import Band

    if not isinstance(method.bands, Mapping):
        return f"Method.bands must map scene names to Bands, got {method.bands!r}"
    for scene, band in method.bands.items():
        if not (isinstance(band, Band) or callable(band)):
            return (f"Method.bands[{scene!r}] must be a sphverify.expected.Band or a callable "
                    f"of the options, got {band!r}")
    if not isinstance(method.resolutions, Mapping):
        return (f"Method.resolutions must map scene names to (full, quick) pairs, got "
                f"{method.resolutions!r}")
    for scene, plan in method.resolutions.items():
        if not (isinstance(plan, (tuple, list)) and len(plan) == 2
                and all(_is_resolutions(part) for part in plan)):
            return (f"Method.resolutions[{scene!r}] must be a pair (full, quick) of non-empty "
                    f"tuples of integers >= 2, got {plan!r}")
    return ""


def _load() -> dict[str, Method]:
    found: dict[str, Method] = {}
    for ep in entry_points(group=GROUP):
        package = _package(ep)
        try:
            method = ep.load()
            problem = _problem(ep, method)
        except Exception as err:  # any failure of a third-party import is reported, not raised
            problem = f"{type(err).__name__}: {err}"
        if not problem and ep.name in found:
            problem = f"method {ep.name!r} is also provided by {found[ep.name].package}"
        if problem:
            warnings.warn(f"sphverify: method {ep.name!r} from package {package!r} is not "
                          f"registered: {problem}", MethodPluginWarning, stacklevel=3)
            continue
        found[ep.name] = replace(method, package=package)
        _modules[ep.name] = tuple(dict.fromkeys(
            [ep.value.split(":")[0].strip(), getattr(method.solve, "__module__", None) or ""]))
    return found


def plugin_methods() -> Mapping[str, Method]:
    """The third-party methods by name (entry points loaded on the first call)."""
    global _loaded
    if _loaded is None:
        _loaded = {}  # an entry point that builds scenes while it loads sees none, not a loop
        _loaded = _load()
    return _loaded


def reload_plugins() -> Mapping[str, Method]:
    """Forget the loaded entry points and load them again (after installing a package)."""
    global _loaded
    _loaded = None
    _modules.clear()
    plugin_source_files.cache_clear()
    return plugin_methods()


def extend_scene(scene):
    """``scene`` with the third-party methods that name it added to its methods."""
    extra = [m for m in plugin_methods().values() if scene.name in m.scenes]
    if not extra:
        return scene
    return replace(
        scene,
        methods=scene.methods + tuple(m.name for m in extra if m.name not in scene.methods))


def extend_expectation(scene, expected):
    """``expected`` (a :class:`~sphverify.expected.Expectation` of ``scene``) with the bands
    and sweep resolutions that the third-party methods naming ``scene`` declare for it."""
    extra = [m for m in plugin_methods().values() if scene.name in m.scenes]
    if not extra:
        return expected
    return replace(
        expected,
        bands={**expected.bands, **{m.name: m.bands[scene.name] for m in extra
                                    if scene.name in m.bands}},
        method_resolutions={**expected.method_resolutions,
                            **{m.name: m.resolutions[scene.name] for m in extra
                               if scene.name in m.resolutions}})


def _package_files(module_name: str) -> list[Path]:
    """The source files of the top-level package (or single module) ``module_name`` is in."""
    top = module_name.split(".")[0]
    module = sys.modules.get(top)
    if module is None:
        try:
            module = importlib.import_module(top)
        except Exception:
            return []
    paths = getattr(module, "__path__", None)
    if paths is not None:  # a package (a namespace package may span several directories)
        return sorted(p for root in paths for p in Path(root).rglob("*.py"))
    file = getattr(module, "__file__", None)
    return [Path(file)] if file else []


@lru_cache(maxsize=None)
def plugin_source_files(name: str) -> tuple[Path, ...]:
    """The source files that make the third-party method ``name``: every ``*.py`` file of the
    top-level package of its entry point's module and of its solver's module (the code a run
    by it executes, beside sphverify's own); empty for a method that is not a plugin.
    Computed once per process (:func:`reload_plugins` forgets it)."""
    if name not in plugin_methods():
        return ()
    files: dict[Path, None] = {}
    for module_name in _modules.get(name, ()):
        if module_name:
            files.update(dict.fromkeys(p.resolve() for p in _package_files(module_name)))
    return tuple(sorted(files))
