"""The layering of the package, read from its import graph.

- The physics libraries (``sph``, ``grid``, ``exact``, ``stellar``, ``physics``, ``march``) take
  and return arrays and plain parameters: they import nothing of the pipeline.
- The references never import the SPH code and the SPH code imports no reference: independence
  is what makes the comparison worth anything.
- Each method adapter (``methods/``) reaches one library family; scenes (``cases``) state
  physics and import no solver, so building a scene needs neither numba nor FiPy.
"""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import sphverify
from sphverify.scene import tomllib  # tomllib, or tomli on Python 3.10

PACKAGE = Path(sphverify.__file__).parent
ROOT = PACKAGE.parent
PIPELINE = ("scene", "catalogue", "solution", "methods", "cases", "report", "sweep", "store",
            "cli",
            "verify")
LIBRARIES = ("sph", "grid", "exact", "stellar", "physics", "march", "stability")
REFERENCES = ("grid", "exact", "stellar")
#: adapter module -> the library families it may reach
ADAPTERS = {"sph": {"sph"}, "grid": {"grid"}, "exact": {"exact"}, "ode": {"stellar"}}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    package = ".".join(("sphverify",) + path.relative_to(PACKAGE).parent.parts)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative import: resolve against the module's package
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            names.add(base)
    return {n for n in names if n.startswith("sphverify.")}


def _top(name: str) -> str:
    return name.split(".")[1]


def _modules(*parts: str) -> list[Path]:
    found = []
    for part in parts:
        if (PACKAGE / f"{part}.py").exists():
            found.append(PACKAGE / f"{part}.py")
        found += sorted((PACKAGE / part).rglob("*.py")) if (PACKAGE / part).is_dir() else []
    return found


@pytest.mark.parametrize("path", _modules(*LIBRARIES), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_libraries_import_nothing_of_the_pipeline(path):
    bad = {n for n in _imports(path) if _top(n) in PIPELINE}
    assert not bad, f"{path.relative_to(PACKAGE)} imports {bad}"


@pytest.mark.parametrize("path", _modules(*REFERENCES), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_references_do_not_import_sph(path):
    bad = {n for n in _imports(path) if _top(n) == "sph"}
    assert not bad, f"{path.relative_to(PACKAGE)} imports {bad}"


@pytest.mark.parametrize("path", _modules("sph"), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_sph_imports_no_reference(path):
    bad = {n for n in _imports(path) if _top(n) in REFERENCES}
    assert not bad, f"{path.relative_to(PACKAGE)} imports {bad}"


@pytest.mark.parametrize("adapter", sorted(ADAPTERS))
def test_each_adapter_reaches_one_library_family(adapter):
    reached = {_top(n) for n in _imports(PACKAGE / "methods" / f"{adapter}.py")}
    # the exact adapter reaches none: the closed forms come with the scene
    assert reached & set(LIBRARIES) - {"physics", "march"} <= ADAPTERS[adapter]


@pytest.mark.parametrize("path", _modules("cases"), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_scenes_import_no_solver(path):
    bad = {n for n in _imports(path) if _top(n) in ("sph", "grid", "methods", "report")}
    assert not bad, f"{path.relative_to(PACKAGE)} imports {bad}"


def _run(code: str) -> list[str]:
    """Run ``code`` in a fresh interpreter with numba unimportable; the sphverify modules it
    loaded."""
    probe = ("import sys; sys.modules['numba'] = None\n" + code + "\n"
             "print(' '.join(m for m in sys.modules if m.startswith('sphverify.')))")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return result.stdout.split()


def test_a_reference_scene_builds_and_solves_without_numba():
    loaded = _run("from sphverify.catalogue import make_scene\n"
                  "from sphverify.methods import solve\n"
                  "sol = solve(make_scene('sphere-robin'), 'fipy', 8)\n"
                  "assert sol.T.shape == (8,)\n"
                  "solve(make_scene('lane-emden'), 'ode', 6)\n"
                  "solve(make_scene('slab-robin'), 'skfem', 8)")
    assert not [m for m in loaded if _top(m) == "sph"]


def test_without_numba_an_sph_run_fails_loudly():
    result = subprocess.run(
        [sys.executable, "-c", "import sys; sys.modules['numba'] = None\n"
         "from sphverify.catalogue import make_scene\nfrom sphverify.methods import solve\n"
         "solve(make_scene('bar-steady'), 'sph', 25)"], capture_output=True, text=True)
    assert result.returncode != 0 and "numba" in result.stderr


def test_the_sph_package_loads_no_reference():
    loaded = subprocess.run(
        [sys.executable, "-c", "import sys, sphverify.sph, sphverify.methods.sph\n"
         "print(' '.join(m for m in sys.modules if m.startswith('sphverify.')))"],
        capture_output=True, text=True, check=True).stdout.split()
    assert not [m for m in loaded if _top(m) in REFERENCES]


def test_every_package_is_installed():
    # the package list in pyproject.toml is explicit (it maps references/ into the package):
    # a subpackage missing from it would be absent from a non-editable install
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
                 ["packages"])
    tree = {".".join(p.parent.relative_to(ROOT).parts) for p in PACKAGE.rglob("__init__.py")}
    assert tree | {"sphverify.references"} == listed


def _private_imports(path: Path) -> list[str]:
    """Names starting with one underscore that ``path`` imports from another sphverify
    module (``from sphverify.x import _name``)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    here = ".".join(("sphverify",) + path.relative_to(PACKAGE).with_suffix("").parts)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("sphverify") \
                and node.module != here:
            found += [f"{node.module}.{a.name}" for a in node.names
                      if a.name.startswith("_") and not a.name.startswith("__")]
    return found


@pytest.mark.parametrize("path", _modules(*PIPELINE, *LIBRARIES),
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_imports_another_modules_private_names(path):
    # a name another module needs is part of its interface: public, or the code moves
    assert not _private_imports(path), _private_imports(path)


def _part_graph() -> dict[str, set[str]]:
    """The package's parts (``scene``, ``cases``, ``methods``, ...: top-level modules and
    packages) and the parts each imports, deferred imports included."""
    graph: dict[str, set[str]] = {}
    for path in PACKAGE.rglob("*.py"):
        part = path.relative_to(PACKAGE).parts[0].removesuffix(".py")
        graph.setdefault(part, set()).update(
            _top(name) for name in _imports(path) if _top(name) != part)
    return graph


def test_the_import_graph_of_the_parts_has_no_cycle():
    # nothing runs back up: a scene is data (scene imports no other part), the cases
    # register scenes, the catalogue composes them with the methods of installed packages
    graph = _part_graph()
    assert graph.get("scene", set()) == set(), graph.get("scene")
    done, path = set(), []

    def visit(part):
        if part in path:
            raise AssertionError("import cycle: " + " -> ".join(path[path.index(part):]
                                                                 + [part]))
        if part in done:
            return
        path.append(part)
        for other in sorted(graph.get(part, ())):
            visit(other)
        path.pop()
        done.add(part)

    for part in sorted(graph):
        visit(part)
