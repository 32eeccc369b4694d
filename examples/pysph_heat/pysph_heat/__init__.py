"""pysph_heat: Brookshaw's SPH conduction operator written as a PySPH ``Equation``, on fixed
particles with mirror boundaries, evaluated by PySPH's compiled ``SPHEvaluator``;
:mod:`pysph_heat.sphverify_method` registers it as the sphverify method ``pysph``."""

from pysph_heat.equations import BrookshawConduction
from pysph_heat.solver import Conduction, Mirror, march, steady

__all__ = ["BrookshawConduction", "Conduction", "Mirror", "march", "steady"]
