"""Verification metrics: error norms, observed orders, Richardson extrapolation and GCI,
energy budgets, pass criteria."""

from sphverify.verify.convergence import (OrderFit, Richardson, fit_order, observed_orders,
                                          richardson)
from sphverify.verify.criteria import BandResult, check_band
from sphverify.verify.gci import GCIRow, exact_volume_mean, gci_row, scene_exact_mean, volume_mean
from sphverify.verify.norms import energy_budget_error, errors_against, relative_errors

__all__ = [
    "relative_errors", "errors_against", "energy_budget_error",
    "OrderFit", "fit_order", "observed_orders", "Richardson", "richardson",
    "BandResult", "check_band",
    "GCIRow", "gci_row", "volume_mean", "exact_volume_mean", "scene_exact_mean",
]
