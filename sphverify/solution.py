"""The one result type every method returns, and its cost record."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

__all__ = ["Cost", "Solution"]


@dataclass(frozen=True)
class Cost:
    """What a run cost: wall time (s), time steps, degrees of freedom, peak memory (MiB)."""

    wall_s: float
    steps: int
    dof: int
    peak_mib: float | None = None


@dataclass(frozen=True)
class Solution:
    """A method's answer to a scene at one resolution.

    Attributes
    ----------
    scene, method, resolution : what was solved, how, and at which resolution (particles,
        cells or elements).
    params : the resolved scene parameters the run used.
    options : the resolved method options the run used (kernel, h/spacing, ... for SPH).
    x : positions (1D) or radii at which the fields are given, shape (n,).
    fields : named arrays on ``x`` at time ``t``; ``"T"`` is the temperature.
    weights : volume of each point (1D length, or shell volume for radial profiles), used by
        the volume-weighted norms; shape (n,).
    t : time of the fields (``math.inf`` for a steady solution).
    cost : wall time, steps, degrees of freedom.
    luminosity : ``(t, L)`` arrays for scenes with a radiating boundary, else None.
    energy_error : ``|E(t) - E(0) + int L dt| / E(0)`` for time-dependent runs, else None.
    meta : method-specific facts worth keeping (time step, neighbour count, ...).
    """

    scene: str
    method: str
    resolution: int
    params: Mapping[str, Any]
    x: np.ndarray
    fields: Mapping[str, np.ndarray]
    weights: np.ndarray
    t: float
    cost: Cost
    luminosity: tuple[np.ndarray, np.ndarray] | None = None
    energy_error: float | None = None
    meta: Mapping[str, Any] = field(default_factory=dict)
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        n = np.shape(self.x)[0]
        for name, values in self.fields.items():
            if np.shape(values)[0] != n:
                raise ValueError(f"field {name!r} has {np.shape(values)[0]} values for {n} points")
            if not np.all(np.isfinite(values)):
                raise FloatingPointError(
                    f"{self.method} on {self.scene} (n={self.resolution}) produced non-finite "
                    f"values in field {name!r}"
                )
        if np.shape(self.weights) != (n,):
            raise ValueError(f"weights have shape {np.shape(self.weights)}, expected ({n},)")

    @property
    def T(self) -> np.ndarray:
        return self.fields["T"]

    @property
    def steady(self) -> bool:
        return math.isinf(self.t)
