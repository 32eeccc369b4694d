"""SPH heat diffusion: kernels, neighbour lists, particle sets, operators, time integration."""

from sphverify.sph.conduction import ConductionOperator, conduction_rate
from sphverify.sph.kernels import KERNELS, get_kernel, kernel_names
from sphverify.sph.neighbours import NeighbourList, find_neighbours
from sphverify.sph.operator import BrookshawOperator, conduction_operator

__all__ = [
    "ConductionOperator",
    "conduction_rate",
    "BrookshawOperator",
    "conduction_operator",
    "find_neighbours",
    "NeighbourList",
    "KERNELS",
    "get_kernel",
    "kernel_names",
]
