"""The radiative free surface of Brookshaw (1994) and the free-surface detector of Marrone et
al. (2010)."""

from sphverify.sph.surface.calibration import *  # noqa: F401,F403
from sphverify.sph.surface.calibration import DETECTION_EIGENVALUE, __all__  # noqa: F401
