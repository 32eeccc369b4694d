"""The ``sphverify`` command: list cases, run one, sweep resolutions, write the report.

    sphverify cases
    sphverify run SCENE --method sph --n 100 [--set key=value ...] [--option key=value ...] [--json]
    sphverify run my-case.toml --method sph --n 100
    sphverify sweep SCENE --method sph --n 25 50 100 [--set ...] [--option ...] [--json]
                    [--scheduler ADDRESS|local]
    sphverify report [--quick] [--out reports] [--methods METHOD ...]
    sphverify options SCENE [--method M] [--json]
    sphverify stability --kernel cubic --dim 1 --h-factor 1.5 --integrator modified-euler \
        --placement lattice --n 64 [--operator brookshaw] [--stages S] [--dt DT] [--json]

``--set`` overrides a scene parameter (physics), ``--option`` a method option (for SPH the
kernel, h/spacing, placement, integrator, ...).

Errors in the input (unknown names, bad values) print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from contextlib import contextmanager
from pathlib import Path

from sphverify.store import DEFAULT_STORE, jsonable
from sphverify.cluster import WorkerLost
from sphverify.pools import sigterm_exits

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.ArgumentDefaultsHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message):  # one line, no usage dump, as for every other bad input
        raise SystemExit(_fail(message))


def _fail(message: str) -> int:
    print(f"sphverify: error: {message}", file=sys.stderr)
    return 2


def _overrides(pairs: list[str], flag: str = "--set") -> dict[str, str]:
    out = {}
    for pair in pairs or []:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ValueError(f"{flag} expects key=value, got {pair!r}")
        out[key.strip()] = value.strip()
    return out


def _scene(name: str, pairs: list[str]):
    """A registered scene by name, or one read from a TOML file (``*.toml``), with overrides."""
    from sphverify.catalogue import load_scene, make_scene

    overrides = _overrides(pairs)
    if name.endswith(".toml"):
        base = load_scene(name)
        return make_scene(base.name, {**base.params, **overrides}) if overrides else base
    return make_scene(name, overrides)


#: the grid methods' time settings, scene parameters once: ``--set`` passes them to the method
_TIME_SETTINGS = ("time_scheme", "time_grading", "n_steps", "nonlinear_tol", "max_iter")


def _scene_and_options(args):
    """The scene with its ``--set`` overrides, and the method's options: ``--option``, and a
    grid time setting given with ``--set`` (``--set n_steps=400``), which goes to the method;
    any other ``--set`` key is a scene parameter (physics)."""
    from sphverify.methods import get_method
    from sphverify.catalogue import load_scene, make_scene

    pairs = _overrides(args.set)
    base = load_scene(args.scene) if args.scene.endswith(".toml") else make_scene(args.scene)
    options = {}
    moved = [k for k in pairs if k in _TIME_SETTINGS and k not in base.params]
    if moved and args.method in base.methods:
        defaults = get_method(args.method).defaults(base)
        options = {key: pairs.pop(key) for key in moved if key in defaults}
    options.update(_overrides(args.option, "--option"))
    return _scene(args.scene, [f"{k}={v}" for k, v in pairs.items()]), options


def _print_json(obj) -> None:
    # strict JSON: a non-finite number is null, named in the object's "nonfinite" note
    print(json.dumps(jsonable(obj), allow_nan=False))


def _number(record: dict, section: str, key: str, spec: str) -> str:
    """``record[section][key]`` formatted by ``spec``; a non-finite one (stored as None) as what
    the record's ``"nonfinite"`` note says it was (nan, inf)."""
    value = record[section][key]
    if value is None:
        text = (record.get("nonfinite") or {}).get(f"{section}.{key}", "null")
        return format(text, spec.rstrip("eEfFgG%").split(".")[0] or "")
    return format(value, spec)


def _workers(text: str) -> int:
    """``--workers``: a whole number of processes, at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1 (1 runs in this process), "
                                         f"got {value}")
    return value


def _announce(line: str) -> None:
    print(f"sphverify: {line}", file=sys.stderr, flush=True)


@contextmanager
def _executor(args):
    """The Dask cluster's executor with ``--scheduler``, else None (the local pool)."""
    if args.scheduler is None:
        yield None
        return
    from sphverify.cluster import cluster_executor

    with cluster_executor(args.scheduler, workers=args.workers) as executor:
        yield executor


def _cmd_cases(args) -> int:
    from sphverify.scene import SCENES
    from sphverify.catalogue import make_scene, scene_names

    from sphverify.methods.plugins import plugin_methods

    names = scene_names()
    packages = {m.name: m.package for m in plugin_methods().values()}
    if args.json:
        _print_json([{"scene": n, "methods": list(make_scene(n).methods),
                      "method_packages": {m: packages[m] for m in make_scene(n).methods
                                          if m in packages},
                      "params": dict(SCENES[n].defaults),
                      "description": SCENES[n].description} for n in names])
        return 0
    width = max(map(len, names))
    for name in names:
        scene = make_scene(name)
        print(f"{name:<{width}}  [{', '.join(scene.methods)}]  {scene.description}")
    for method in plugin_methods().values():
        print(f"method {method.name!r} from package {method.package!r}: "
              f"{', '.join(method.scenes)}")
    return 0


def _cmd_run(args) -> int:
    from sphverify.sweep import run_case

    from sphverify.methods import option_table

    scene, options = _scene_and_options(args)
    table = option_table(scene, args.method)
    if table is not None and "progress" in table and "progress" not in options:
        # a bar on a terminal for the runs that have one (the star's relaxation, the cooling
        # bodies' time steps), never in a pipe or a log
        options = {**options, "progress": sys.stderr.isatty()}
    record = jsonable(run_case(scene, args.method, args.n, options, announce=_announce))
    if args.json:
        _print_json(record)
    else:
        l1, l2, linf = (_number(record, "errors", k, ".3e") for k in ("l1", "l2", "linf"))
        print(f"{scene.name} {args.method} n={args.n}: L1 {l1}  L2 {l2}  "
              f"Linf {linf}  wall {record['wall_s']:.3f} s  steps {record['steps']}")
    return 0


def _cmd_sweep(args) -> int:
    from sphverify.store import ResultStore
    from sphverify.sweep import sweep

    store = None if args.no_store else ResultStore(args.store)
    scene, options = _scene_and_options(args)
    with _executor(args) as executor:
        result = sweep(scene.name, args.method, args.n, dict(scene.params), options, store=store,
                       workers=args.workers, progress=not args.json, executor=executor,
                       announce=_announce)
    if args.json:
        _print_json(result.as_json())
        return 0
    print(f"{'n':>6} {'L1':>10} {'L2':>10} {'Linf':>10} {'wall s':>8}  run")
    for run in result.runs:
        l1, l2, linf = (_number(run, "errors", k, ">10.3e") for k in ("l1", "l2", "linf"))
        print(f"{run['n']:>6} {l1} {l2} {linf} {run['wall_s']:>8.3f}  "
              f"{'stored' if run.get('reused') else 'computed'}")
    fits = {norm: result.order_fit(norm) for norm in ("l1", "l2", "linf")}
    print("observed order (least squares, ± standard error): " + "  ".join(
        f"{norm} {order:.2f} ± {stderr:.2f}" for norm, (order, stderr) in fits.items()))
    return 0


def _cmd_report(args) -> int:
    from sphverify.report import write_report
    from sphverify.store import ResultStore

    store = None if args.no_store else ResultStore(args.store)
    try:
        with _executor(args) as executor:
            paths = write_report(Path(args.out), quick=args.quick, store=store,
                                 workers=args.workers, methods=args.methods, executor=executor,
                                 progress=True)
    except RuntimeError as err:  # the report is written; some case raised and is shown there
        return _fail(str(err))
    for path in paths:
        print(path)
    return 0


_SCHEDULER = ("run on the Dask scheduler at ADDRESS (tcp://host:port), or 'local' for a "
              "LocalCluster of --workers processes; needs the extra .[cluster]")


def _cmd_options(args) -> int:
    from sphverify.methods import get_method, option_table
    from sphverify.catalogue import load_scene, make_scene

    scene = load_scene(args.scene) if args.scene.endswith(".toml") else make_scene(args.scene)
    methods = [args.method] if args.method else list(scene.methods)
    tables = {}
    for method in methods:
        table = option_table(scene, method)
        tables[method] = table.rows() if table is not None else [
            {"option": k, "type": type(v).__name__, "default": v, "valid": "", "applies": "",
             "help": ""} for k, v in get_method(method).defaults(scene).items()]
    if args.json:
        _print_json({"scene": scene.name, "methods": tables})
        return 0
    for method, rows in tables.items():
        print(f"{scene.name} --method {method}: {len(rows)} option(s)")
        if not rows:
            continue
        width = {key: max(len(key), *(len(str(row[key])) for row in rows))
                 for key in ("option", "type", "default", "valid")}
        print("  " + "  ".join(f"{key:<{width[key]}}" for key in width) + "  help")
        for row in rows:
            applies = row["applies"]
            applies = ("" if applies in ("always", "") else f" ({applies})"
                       if applies == "display only" else f" (when {applies})")
            print("  " + "  ".join(f"{str(row[key]):<{width[key]}}" for key in width)
                  + f"  {row['help']}{applies}")
    return 0


def _stability_default(name: str):
    """The default of ``stability_limits``'s argument ``name``: declared there, once."""
    import inspect

    from sphverify.stability import stability_limits

    return inspect.signature(stability_limits).parameters[name].default


def _cmd_stability(args) -> int:
    from sphverify.stability import stability_limits

    limits = stability_limits(kernel=args.kernel, dim=args.dim, h_factor=args.h_factor,
                              integrator=args.integrator, placement=args.placement, n=args.n,
                              operator=args.operator, jitter=args.jitter, seed=args.seed,
                              steps=args.steps, dt=args.dt, stages=args.stages)
    record = limits.as_dict()
    if args.dt is None:
        del record["amplification"]
    if args.stages is None:
        del record["stages"]
    if args.json:
        _print_json(record)
        return 0
    print(f"{args.operator} {args.kernel} {args.dim}D h/spacing {args.h_factor:g} "
          f"{args.integrator} {args.placement} N={limits.n}: dt_max kappa/spacing^2")
    for key in ("continuum", "lattice", "eigen", "measured", "gershgorin", "amplification"):
        if key in record:
            print(f"  {key:<13} {record[key]:.5g}")
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="sphverify", description="Verification suite for SPH heat diffusion")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    cases = sub.add_parser("cases", help="list the registered scenes")
    cases.add_argument("--json", action="store_true", help="print one JSON array")
    cases.set_defaults(func=_cmd_cases)

    def common(p, many: bool):
        p.add_argument("scene", help="a registered scene name, or a TOML file naming one")
        p.add_argument("--method", default="sph",
                       help="the method (sphverify cases lists each scene's)")
        if many:
            p.add_argument("--n", type=int, nargs="+", required=True, help="resolutions")
        else:
            p.add_argument("--n", type=int, required=True, help="resolution")
        p.add_argument("--set", action="append", metavar="KEY=VALUE", default=[],
                       help="override a scene parameter (repeatable)")
        p.add_argument("--option", action="append", metavar="KEY=VALUE", default=[],
                       help="set a method option (repeatable)")
        p.add_argument("--json", action="store_true", help="print one JSON object")

    run = sub.add_parser("run", help="run one scene at one resolution")
    common(run, many=False)
    run.set_defaults(func=_cmd_run)

    sweep = sub.add_parser("sweep", help="run one scene over resolutions")
    common(sweep, many=True)
    sweep.add_argument("--workers", type=_workers, default=2, help="processes of the pool")
    sweep.add_argument("--store", default=str(DEFAULT_STORE), help="the results store (SQLite)")
    sweep.add_argument("--no-store", action="store_true", help="do not read or write the store")
    sweep.add_argument("--scheduler", metavar="ADDRESS", help=_SCHEDULER)
    sweep.set_defaults(func=_cmd_sweep)

    report = sub.add_parser("report", help="write the verification report")
    report.add_argument("--quick", action="store_true", help="small resolutions only")
    report.add_argument("--out", default="reports",
                        help="folder of README.md, the HTML pages and fig/")
    report.add_argument("--workers", type=_workers, default=2, help="processes of the pool")
    report.add_argument("--store", default=str(DEFAULT_STORE), help="the results store (SQLite)")
    report.add_argument("--no-store", action="store_true", help="do not read or write the store")
    report.add_argument("--methods", nargs="+", metavar="METHOD",
                        help="only the cases these methods solve, by these methods")
    report.add_argument("--scheduler", metavar="ADDRESS", help=_SCHEDULER)
    report.set_defaults(func=_cmd_report)

    stability = sub.add_parser("stability", help="explicit time-step limits of one case")
    d = _stability_default
    stability.add_argument("--kernel", default=d("kernel"), help="smoothing kernel")
    stability.add_argument("--dim", type=int, default=d("dim"), help="dimension, 1 to 3")
    stability.add_argument("--h-factor", type=float, default=d("h_factor"), help="h / spacing")
    stability.add_argument("--integrator", default=d("integrator"),
                           help="euler | modified-euler | rkl2")
    stability.add_argument("--placement", default=d("placement"),
                           help="lattice | jitter | frac (1D) | glass (3D)")
    stability.add_argument("--n", type=int, default=d("n"), help="particles per axis (6 to 24 "
                           "for the glass)")
    stability.add_argument("--operator", default=d("operator"),
                           help="brookshaw | brookshaw-harmonic | renormalised | double-sum | "
                           "double-adjoint")
    stability.add_argument("--stages", type=int, default=d("stages"),
                           help="RKL2's stages (integrator rkl2 only)")
    stability.add_argument("--jitter", type=float, default=d("jitter"), help="in spacings")
    stability.add_argument("--seed", type=int, default=d("seed"),
                           help="seed of the jitter, glass and perturbation")
    stability.add_argument("--steps", type=int, default=d("steps"),
                           help="steps per run of the measured limit")
    stability.add_argument("--dt", type=float, default=d("dt"), help="also the amplification "
                           "of this step (in spacing^2/kappa) over --steps steps")
    stability.add_argument("--json", action="store_true", help="print one JSON object")
    stability.set_defaults(func=_cmd_stability)

    options = sub.add_parser("options", help="every option of a scene's methods: type, "
                             "default, valid values, when it applies, help")
    options.add_argument("scene", help="a registered scene name, or a TOML file naming one")
    options.add_argument("--method", default=None,
                         help="one method (default: every method of the scene)")
    options.add_argument("--json", action="store_true", help="print one JSON object")
    options.set_defaults(func=_cmd_options)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    # a warning of the libraries (an overflow in numpy, say) as one line, not two
    where = Path(filename).name
    print(f"sphverify: warning: {category.__name__}: {message} ({where}:{lineno})",
          file=sys.stderr)


@contextmanager
def _warnings_in_one_line():
    shown = warnings.showwarning
    warnings.showwarning = _one_line_warning
    try:
        yield
    finally:
        warnings.showwarning = shown


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        # a sweep or report stopped by SIGTERM stops its workers too
        with sigterm_exits(), _warnings_in_one_line():
            status = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not at the interpreter's exit
        return status
    except BrokenPipeError:
        # the reader went away (``--json | head``): stop quietly, as a filter killed by SIGPIPE
        # would. Python's documented handling: point stdout at devnull so the flush at exit
        # does not raise again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, the shell's status of a writer whose reader left
    except (ValueError, FloatingPointError, OSError, WorkerLost) as err:
        return _fail(str(err))
    except ArithmeticError as err:  # a float out of range (overflow, a step that underflowed)
        given = " ".join(f"--set {p}" for p in getattr(args, "set", []) or []) + " " + \
            " ".join(f"--option {p}" for p in getattr(args, "option", []) or [])
        return _fail(f"a number left the float range ({type(err).__name__}: {err})"
                     + (f" with {given.strip()}: choose values nearer the defaults"
                        if given.strip() else ""))
    except MemoryError as err:  # a resolution too large for this machine (numpy says how much)
        return _fail(f"out of memory: {err or 'an allocation failed'}; choose a smaller --n")
    except KeyboardInterrupt:
        print("sphverify: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
