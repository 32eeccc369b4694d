"""The ``exact`` method: a scene's closed-form solution sampled at ``resolution`` points."""

from __future__ import annotations

import time

import numpy as np

from sphverify.methods import register_method
from sphverify.methods.options import OptionTable
from sphverify.scene import Scene
from sphverify.solution import Cost, Solution


def sample_points(scene: Scene, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` cell-centred points on the scene's domain and the volume each stands for.

    A scene's own ``extent`` gives ``[0, extent]`` with unit weights per length; planar kinds
    (``bar``, ``slab``, ``planar``) span ``[0, L]`` with ``L`` from the scene (1 when it has
    none); radial kinds (``sphere``, ``spherical``) span ``[0, R]`` with shell
    volumes :math:`4\\pi r^2 \\Delta r` as weights (:attr:`Scene.domain`).
    """
    extent, radial = scene.domain
    edges = np.linspace(0.0, extent, n + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    if radial:
        return centres, 4.0 * np.pi / 3.0 * (edges[1:] ** 3 - edges[:-1] ** 3)
    return centres, np.diff(edges)


@register_method("exact", table=lambda scene: OptionTable(()), resolution="points N")
def solve_exact(scene: Scene, resolution: int, options) -> Solution:
    """The scene's closed form sampled at ``resolution`` cell-centred points."""
    if scene.exact is None:
        raise ValueError(f"scene {scene.name!r} has no exact solution")
    start = time.perf_counter()
    x, weights = sample_points(scene, resolution)
    t = scene.t_end
    values = np.asarray(scene.exact(x, t), dtype=float)
    return Solution(
        scene=scene.name, method="exact", resolution=resolution, params=dict(scene.params),
        x=x, fields={scene.field: values}, weights=weights, t=t,
        cost=Cost(wall_s=time.perf_counter() - start, steps=0, dof=resolution),
    )
