"""The catalogue of scenes: every registered scene by name, resolved with its overrides.

:mod:`sphverify.scene` says what a scene is (:class:`~sphverify.scene.Scene`) and how one is
registered; the case modules (:mod:`sphverify.cases`) register the built-in scenes and what
each method is expected to achieve on them (:mod:`sphverify.expected`); the methods of
installed packages that name a scene join its methods and expectations here
(:func:`sphverify.methods.plugins.extend_scene`). This module sits above all three, so that
none of them imports back up.

Examples
--------
>>> from sphverify.catalogue import make_scene
>>> scene = make_scene("sphere-robin", {"H": 4.0})
>>> scene.params["H"], scene.kind, scene.has("robin-boundary")
(4.0, 'sphere', True)
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from sphverify.cases import scene_names
from sphverify.expected import Expectation, expectation_of
from sphverify.methods.plugins import extend_expectation, extend_scene
from sphverify.scene import SCENES, Scene, coerce, tomllib

__all__ = ["make_scene", "load_scene", "scene_names", "expectation"]


def expectation(scene: Scene) -> Expectation:
    """What every method of ``scene`` is expected to achieve on it: the built-in methods'
    bands and sweeps (:mod:`sphverify.expected`) with those installed packages declare."""
    return extend_expectation(scene, expectation_of(scene))


def make_scene(name: str, overrides: Mapping[str, Any] | None = None) -> Scene:
    """Resolve the registered scene ``name`` with ``overrides`` into a :class:`Scene`.

    Unknown names and keys, ill-typed values and values outside their physical range raise
    ``ValueError`` naming the bad value.
    """
    if name not in SCENES:
        raise ValueError(f"unknown scene {name!r}; known scenes: {', '.join(sorted(SCENES))}")
    spec = SCENES[name]
    params = dict(spec.defaults)
    for key, value in (overrides or {}).items():
        if key not in spec.defaults:
            raise ValueError(
                f"scene {name!r} has no parameter {key!r}; "
                f"its parameters are: {', '.join(sorted(spec.defaults))}"
            )
        params[key] = coerce(f"scene {name!r}", key, value, spec.defaults[key])
    # methods of installed packages that name this scene join its methods
    return extend_scene(spec.build(MappingProxyType(params)))


def load_scene(path: str | Path) -> Scene:
    """Load a scene from a TOML file.

    The file names a registered scene and overrides its parameters::

        scene = "sphere-robin"
        [params]
        H = 4.0
        t_end = 0.05
    """
    with open(path, "rb") as f:
        data = tomllib.load(f)
    if "scene" not in data:
        raise ValueError(f"{path}: missing the key 'scene' naming a registered scene")
    unknown = set(data) - {"scene", "params"}
    if unknown:
        raise ValueError(f"{path}: unknown top-level keys {sorted(unknown)}")
    if not isinstance(data["scene"], str):
        raise ValueError(f"{path}: the key 'scene' must be one scene name (a string, "
                         f"scene = \"slab-robin\"), got {data['scene']!r}")
    params = data.get("params", {})
    if not isinstance(params, dict):
        raise ValueError(f"{path}: the key 'params' must be a table of parameters "
                         f"([params] with key = value lines), got {params!r}")
    for key, value in params.items():
        if not isinstance(value, (str, int, float, bool)):
            raise ValueError(f"{path}: parameter {key!r} in [params] must be a number, string "
                             f"or boolean, got {value!r}")
    return make_scene(data["scene"], params)
