"""pytest plugin (entry point ``pytest11``): a method's test run once per scene it solves.

A test marked ``@pytest.mark.sphverify_method("NAME")`` that takes the fixture
``sphverify_case`` runs once for every registered scene whose methods include NAME (built-in
or from an installed package), with ``sphverify_case`` a :class:`Case` of that scene::

    @pytest.mark.sphverify_method("heatsph")
    def test_every_band(sphverify_case):
        sphverify_case.assert_in_band()

Active wherever sphverify is installed; elsewhere ``-p sphverify.pytest_plugin``.
"""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from sphverify import testing

__all__ = ["Case"]


@dataclass(frozen=True)
class Case:
    """One scene and one method, with :mod:`sphverify.testing`'s assertions bound to them."""

    scene: str
    method: str

    def assert_in_band(self, options=None, *, quick: bool = False, overrides=None) -> float:
        return testing.assert_in_band(self.scene, self.method, options, quick=quick,
                                      overrides=overrides)

    def assert_converges(self, resolutions, order: float, tol: float, options=None,
                         **kwargs) -> float:
        return testing.assert_converges(self.scene, self.method, resolutions, order, tol,
                                        options, **kwargs)

    def assert_matches_reference(self, resolutions, max_error: float, options=None,
                                 **kwargs) -> list[float]:
        return testing.assert_matches_reference(self.scene, self.method, resolutions,
                                                max_error, options, **kwargs)


def pytest_configure(config):
    config.addinivalue_line("markers", "sphverify_method(name): run the test once per scene "
                                       "that method solves, as the fixture sphverify_case")


def pytest_generate_tests(metafunc):
    if "sphverify_case" not in metafunc.fixturenames:
        return
    marker = metafunc.definition.get_closest_marker("sphverify_method")
    if marker is None or len(marker.args) != 1:
        raise pytest.UsageError(f"{metafunc.definition.nodeid}: the fixture sphverify_case "
                                "needs @pytest.mark.sphverify_method(NAME)")
    from sphverify.methods import get_method
    from sphverify.catalogue import make_scene, scene_names

    method = marker.args[0]
    get_method(method)  # an unknown name fails here, naming the known ones
    scenes = [name for name in scene_names() if method in make_scene(name).methods]
    metafunc.parametrize("sphverify_case", [Case(name, method) for name in scenes], ids=scenes)
