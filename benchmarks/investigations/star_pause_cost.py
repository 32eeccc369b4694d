"""What one thermal pause of the SPH star costs, by piece, with the kd-tree neighbour pass
and with the compiled cell-grid list (docs/notes/star-thermal-paths.md, "The pauses'
neighbour search").

    NUMBA_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \\
        python -m benchmarks.investigations.star_pause_cost N ['{"eta": 1.0, ...}'] [--repeat K]

On the star's initial particles (``solve``'s stretched ball at the ODE's T, h and rho from one
evaluation of the march's physics; the relaxed star's h spans the same tenfold range from the
centre to the envelope) prints, per piece, the CPU (user and system, from ``getrusage``,
mean of K repeats, default 3) and the minor page faults:

- the neighbour list of (x, h): :func:`sphverify.sph.neighbours.find_neighbours` (a kd-tree
  pass within q_s max h, filtered to the mean support; the number of pairs that pass lists
  is printed against the list's) and :func:`sphverify.sph.hydro.thermal.frozen_neighbours`
  (each particle's own radius q_s h_i);
- a pause's three list users, each without a list (what ``sphverify/methods/star.py`` does
  today: each builds its own by ``find_neighbours``) and on the cell-grid list: the
  luminosity at the pause (``StarLaws.cooling``, on ``split`` ``measured_balance``), the
  frozen laws (``StarLaws.frozen``: the surface term and the detector) and the frozen
  operator (:class:`~sphverify.sph.hydro.thermal.FrozenThermal`, which now builds the
  cell-grid list itself when given none).
"""

import json
import resource
import sys

import numpy as np
from scipy.spatial import cKDTree

import sphverify.methods.star as st
from sphverify.methods import solve
from sphverify.catalogue import make_scene
from sphverify.sph.hydro.model import evaluate
from sphverify.sph.hydro.thermal import FrozenThermal, frozen_neighbours
from sphverify.sph.neighbours import find_neighbours


class _Captured(Exception):
    pass


def initial_state(n, options):
    """The star's particles, physics and laws as ``solve`` sets them up, and one evaluation."""
    state = {}

    def capture(particles, physics, laws, c_v, *args):
        state.update(particles=particles, physics=physics, laws=laws, c_v=c_v)
        raise _Captured

    original = st.relax_star
    st.relax_star = capture
    try:
        solve(make_scene("sph-star"), "sph", n, options)
    except _Captured:
        pass
    finally:
        st.relax_star = original
    rates = evaluate(state["particles"], state["physics"])
    return state["particles"], rates, state["laws"], state["c_v"]


def cost(fun, repeat):
    """Mean user and system CPU (s) and minor page faults of ``fun()`` over ``repeat`` calls,
    after one call that compiles."""
    fun()
    before = resource.getrusage(resource.RUSAGE_SELF)
    for _ in range(repeat):
        fun()
    after = resource.getrusage(resource.RUSAGE_SELF)
    return ((after.ru_utime - before.ru_utime) / repeat,
            (after.ru_stime - before.ru_stime) / repeat,
            (after.ru_minflt - before.ru_minflt) / repeat)


def row(name, figures):
    user, system, faults = figures
    print(f"  {name:<44} user {user:7.3f} s  sys {system:7.3f} s  faults {faults:9.0f}")
    return user + system


def main(argv):
    n = int(argv[0])
    options = {"eta": 1.0, "softening": 0.5, "surface_flux": "photosphere",
               "thermal": "split"}
    if len(argv) > 1 and argv[1].startswith("{"):
        options.update(json.loads(argv[1]))
    repeat = int(argv[argv.index("--repeat") + 1]) if "--repeat" in argv else 3
    p, rates, laws, c_v = initial_state(n, options)
    x, m, rho, h = p.x, p.m, rates.rho, rates.h
    T = p.u / c_v
    support = 2.0
    wide = len(cKDTree(x).query_pairs(support * float(h.max()), output_type="ndarray"))
    fast = frozen_neighbours(x, h)
    print(f"{len(m)} particles, options {options}: h/h_min up to {h.max() / h.min():.1f}; "
          f"the kd-tree pass lists {wide} pairs within q_s max h ({wide / (len(m)**2 / 2):.2f}"
          f" of N^2/2), the mean-support list holds {fast.n_pairs // 2}")
    print("the neighbour list of (x, h):")
    row("find_neighbours (kd-tree, q_s max h)", cost(lambda: find_neighbours(x, h), repeat))
    row("frozen_neighbours (cell grid, q_s h_i)", cost(lambda: frozen_neighbours(x, h), repeat))
    print("a pause's list users (each builds its own list | on the cell-grid list, its build "
          "included):")
    frozen = laws.frozen(x, m, rho, h)
    pieces = {
        "luminosity at the pause (StarLaws.cooling)": (
            lambda: laws.cooling(x, m, rho, h, T),
            lambda: laws.cooling(x, m, rho, h, T, frozen_neighbours(x, h))),
        "frozen laws (StarLaws.frozen)": (
            lambda: laws.frozen(x, m, rho, h),
            lambda: laws.frozen(x, m, rho, h, neighbours=frozen_neighbours(x, h))),
        "frozen operator (FrozenThermal)": (
            lambda: FrozenThermal(x, m, rho, h, c_v, frozen, neighbours=find_neighbours(x, h)),
            lambda: FrozenThermal(x, m, rho, h, c_v, frozen)),
    }
    totals = np.zeros(2)
    for name, (own, shared) in pieces.items():
        totals[0] += row(name + ", own list", cost(own, repeat))
        totals[1] += row(name + ", cell grid", cost(shared, repeat))
    print(f"  the three pieces: {totals[0]:.3f} s of CPU with their own lists, "
          f"{totals[1]:.3f} s on the cell-grid list (one list each; one shared list would "
          f"cost less still)")


if __name__ == "__main__":
    main(sys.argv[1:])
