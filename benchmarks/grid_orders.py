"""Observed L2 orders of the grid references over 8..256 cells, with each run's time error.

    python benchmarks/grid_orders.py SCENE [METHOD ...] [--n 8 16 32 64 128 256] [--json OUT]

Scenes with a closed form are measured against it; the others against their pinned P2
reference at 512 elements (references/pinned-SCENE.json). Tabulates one row per run (cells,
relative L2 error, the run's estimated time error, steps, wall time: the best of ``--repeat``
runs after a warm-up run at the first size) and one per method with the fitted order.
"""

from harness import Benchmark, best   # benchmarks/harness.py (the script's directory)

from sphverify.methods import solve
from sphverify.pinned import load_pinned
from sphverify.catalogue import make_scene
from sphverify.verify import errors_against, fit_order


def main(argv=None) -> None:
    bench = Benchmark(__file__, __doc__, repeat=1, formats={"l2": ".3e", "time error": ".1e",
                                                          "wall s": ".1f", "order": ".3f"})
    bench.parser.add_argument("scene")
    bench.parser.add_argument("methods", nargs="*",
                              default=["fipy", "fipy-naive", "skfem", "skfem-p2"])
    bench.parser.add_argument("--n", type=int, nargs="+", default=[8, 16, 32, 64, 128, 256])
    args = bench.parse(argv)
    scene = make_scene(args.scene)
    reference = None if scene.exact is not None else load_pinned(scene)
    if scene.exact is None and reference is None:
        raise SystemExit(f"{args.scene}: no closed form and no pinned reference")
    for method in args.methods:
        solve(scene, method, args.n[0])  # warm-up: imports, compilation
        errors = []
        for n in args.n:
            wall = best(lambda: solve(scene, method, n), args.repeat, warm=False)
            run = solve(scene, method, n)
            errors.append(errors_against(run, exact=scene.exact, reference=reference)["l2"])
            bench.row(scene=args.scene, method=method, cells=n, l2=errors[-1],
                      **{"time error": run.meta["time_error_l2"], "steps": run.meta["n_steps"],
                         "wall s": wall})
        bench.row(scene=args.scene, method=method, order=fit_order(args.n, errors).order)
    bench.finish()


if __name__ == "__main__":
    main()
