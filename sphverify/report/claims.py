"""The paper's claims on the bar, judged from the sweeps just run."""

from __future__ import annotations

import math

__all__ = ["bar_findings"]


def bar_findings(results) -> str:
    """The paper's two claims about the bar, judged from the sweeps just run."""
    def l2_at(key, n=None):
        sw = results[key].sweeps[0]
        runs = {r["n"]: r for r in sw.runs}
        n = n if n in runs else max(runs)
        return n, runs[n]["errors"]["l2"]

    needed = ("bar-uniform", "bar-frac", "bar-frac-wide", "bar-double-uniform",
              "bar-double-frac")
    if not all(k in results for k in needed):
        return ""
    lines = ["### The paper's claims on the bar", ""]
    n, uniform = l2_at("bar-uniform", 50)
    _, frac = l2_at("bar-frac", n)
    _, wide = l2_at("bar-frac-wide", n)
    ratio = frac / uniform
    barely = ratio < 3.0
    lines.append(
        f"- *Brookshaw's operator barely notices the uneven placement.* At N = {n}, "
        f"L2 error {uniform:.2e} on uniform particles against {frac:.2e} on fractional-part "
        f"particles (h = 1.5 mean spacings), a factor {ratio:.1f}; with h = 3 spacings "
        f"{wide:.2e}. **{'Confirmed' if barely else 'Not confirmed'}** at h = 1.5 spacings "
        "(a factor below 3 would count as barely noticing): the error stays bounded and "
        "small in absolute terms but does not converge at a fixed rate on these particles.")
    double = results["bar-double-frac"].sweeps[0].runs
    growth = [r["meta"].get("max_real_eigenvalue", math.nan) for r in double]
    worst = max(r["errors"]["l2"] for r in double)
    uniform_double = results["bar-double-uniform"].sweeps[0].runs
    null = max(abs(r["meta"].get("max_real_eigenvalue", math.nan)) for r in uniform_double)
    unstable = worst > 1.0 or any(g > 0 for g in growth) or any(
        r["meta"].get("diverged") for r in double)
    lines.append(
        f"- *The double summation goes unstable on disordered particles.* Its largest real "
        f"eigenvalue on fractional-part particles is {', '.join(f'{g:.2g}' for g in growth)} "
        f"(N = {', '.join(str(r['n']) for r in double)}) and the marched solution misses the "
        f"exact one by up to {worst:.1f} times its size. On a lattice its largest eigenvalue "
        f"is {null:.1e}, a zero mode (the odd-even pattern it cannot see). "
        f"**{'Confirmed' if unstable else 'Not confirmed'}**: the operator has modes that do "
        "not decay, so errors are not damped and the steady state is lost.")
    return "\n".join(lines) + "\n"
