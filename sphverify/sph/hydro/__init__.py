"""Moving-particle SPH for a self-gravitating ideal gas, composed of named terms.

smoothing (variable h, grad-h) -> forces (pressure, viscosity, du/dt) + gravity (tree or direct)
-> model (the terms a run names) -> integrate (KDK leapfrog) -> relax (damped, physics criteria);
initial conditions from a stretched glass ball (initial); the radiating star's laws and
thermal paths on top of relax (star, used by :mod:`sphverify.methods.star`).
"""

from sphverify.sph.hydro.gravity import direct_gravity, gravity, tree_gravity
from sphverify.sph.hydro.initial import stretched_ball
from sphverify.sph.hydro.integrate import kdk_step, time_step_limits
from sphverify.sph.hydro.model import (Particles, Physics, Rates, SelfGravity, Viscosity,
                                       energies, evaluate)
from sphverify.sph.hydro.relax import Relaxation, RelaxationNotConverged, free_evolution, relax
from sphverify.sph.hydro.smoothing import SmoothingSolution, adapt_smoothing

__all__ = [
    "adapt_smoothing", "SmoothingSolution", "gravity", "direct_gravity", "tree_gravity",
    "Physics", "Particles", "Rates", "SelfGravity", "Viscosity", "evaluate", "energies",
    "kdk_step", "time_step_limits", "relax", "free_evolution", "Relaxation", "RelaxationNotConverged",
    "stretched_ball",
]
