"""Registered scenes, declared per family; each module registers its scenes with
:func:`sphverify.scene.register_scene` when imported. :mod:`sphverify.catalogue` resolves them
by name (with the methods of installed packages)."""

from sphverify.cases import bar, diffusion, star, stellar, surface  # noqa: F401
from sphverify.scene import SCENES

__all__ = ["scene_names"]


def scene_names() -> list[str]:
    """The names of the registered scenes, sorted."""
    return sorted(SCENES)
