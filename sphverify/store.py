"""Results store: one SQLite row per finished run, written atomically.

A run is keyed by scene, method, resolution, the resolved scene parameters, the resolved method
options, the reference its errors are measured against (:func:`run_key`: the closed form, the
pinned file, or the method and resolution of a reference computed for it; a quick preview's
may be coarser than a full sweep's) and everything else that shapes its result
(:func:`run_inputs`): a fingerprint of the package's source, the source of a method registered
by an entry point, the content of the pinned reference file the scene's reference reads, and
the versions of Python and the numerical libraries. A rerun skips what is done; a change of any
of these never reuses stale rows.

Records are stored as strict JSON: a non-finite number is ``null``, and the record's
``"nonfinite"`` note names each such field with its value (``{"errors.l2": "nan"}``), so a stored
NaN reads back as ``None`` with its reason beside it (:func:`jsonable`).

A store that cannot be used (not a SQLite file, a directory, read-only) is refused when it is
opened, before any run is computed, by a :class:`StoreError` naming the path and what to change.

Beside the runs, the store keeps the *values* of the report sections' heavy computations
(table ``stored_values``): a function decorated with :func:`stored` returns JSON-able data
(numbers, strings, lists, dicts; numpy arrays come back as lists), kept under the function's
name, its arguments and the code fingerprint. Inside :func:`using_values` (the report sets it
up for each section) a call whose value is known returns it without computing; outside, the
function is called as usual. The value always makes the JSON round trip, so what a section
draws and prints from a fresh value and from a stored one is the same.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import platform
import sqlite3
import subprocess
import time
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["ResultStore", "StoreError", "run_key", "run_inputs", "code_fingerprint", "git_commit",
           "software_versions", "reference_fingerprint", "method_fingerprint", "jsonable",
           "to_json", "value_json", "DEFAULT_STORE", "StoredValues", "stored", "using_values"]

DEFAULT_STORE = Path("results") / "sphverify.sqlite"

_SCHEMA = """
CREATE TABLE IF NOT EXISTS run_records (
    key TEXT PRIMARY KEY,
    scene TEXT NOT NULL,
    method TEXT NOT NULL,
    resolution INTEGER NOT NULL,
    params TEXT NOT NULL,
    options TEXT NOT NULL,
    record TEXT NOT NULL,
    versions TEXT NOT NULL,
    created REAL NOT NULL
)
"""

_VALUES_SCHEMA = """
CREATE TABLE IF NOT EXISTS stored_values (
    key TEXT PRIMARY KEY,
    name TEXT NOT NULL,
    code TEXT NOT NULL,
    value TEXT NOT NULL,
    created REAL NOT NULL
)
"""


def git_commit(directory: Path | None = None) -> str:
    """The git commit of the checkout holding ``directory`` (default: the package), with
    ``+modified`` when its tracked files differ from it; ``"unknown"`` outside a checkout (an
    installed copy).

    Changes under ``reports/`` do not count: the report's outputs are tracked there, and
    writing them must not mark the checkout that wrote them as modified.
    """
    where = ["git", "-C", str(directory or Path(__file__).resolve().parent)]
    try:
        head = subprocess.run(where + ["rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10)
        if head.returncode != 0 or not head.stdout.strip():
            return "unknown"
        # pathspecs from the repository's root (:(top)), whatever directory git runs in
        dirty = subprocess.run(where + ["diff", "--quiet", "HEAD", "--", ":(top)",
                                        ":(top,exclude)reports"],
                               capture_output=True, timeout=10).returncode != 0
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head.stdout.strip() + ("+modified" if dirty else "")


@lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """Hash of every source file of the package: results depend on the code that made them."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


@lru_cache(maxsize=1)
def software_versions() -> dict[str, str]:
    import importlib.metadata as md

    versions = {"python": platform.python_version()}
    for name in ("sphverify", "numpy", "numba", "scipy", "fipy", "scikit-fem"):
        try:
            versions[name] = md.version(name)
        except md.PackageNotFoundError:
            versions[name] = "absent"
    versions["code"] = code_fingerprint()
    return versions


def _nonfinite_name(v: float) -> str:
    return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")


def _clean(value: Any, path: str, notes: dict[str, str]) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _clean(v, f"{path}.{k}" if path else str(k), notes)
                for k, v in value.items()}
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        flat = [v for v in value if isinstance(v, (float, np.floating))]
        if len(flat) == len(value) and flat:  # a list of numbers: one note for the list
            bad = [_nonfinite_name(float(v)) for v in flat if not math.isfinite(float(v))]
            if bad:
                kinds = ", ".join(sorted(set(bad)))
                notes[path] = f"{len(bad)} of {len(flat)} entries non-finite ({kinds})"
            return [float(v) if math.isfinite(float(v)) else None for v in flat]
        return [_clean(v, f"{path}[{i}]", notes) for i, v in enumerate(value)]
    if isinstance(value, (np.floating, float)):
        v = float(value)
        if math.isfinite(v):
            return v
        notes[path] = _nonfinite_name(v)
        return None  # JSON has no inf/nan: null, named in the note
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def jsonable(value: Any) -> Any:
    """``value`` as strict JSON data: mappings, lists, finite numbers, strings.

    A non-finite number becomes ``None`` (JSON ``null``, never the string ``"nan"``), and a
    mapping gets the note ``"nonfinite"``: the dotted path of each such field and what it was
    (``{"errors.l2": "nan", "profile.T": "3 of 40 entries non-finite (inf)"}``). A note already
    in ``value`` (a record read back from the store) is kept and extended.

    >>> jsonable({"errors": {"l2": float("nan"), "l1": 0.5}})
    {'errors': {'l2': None, 'l1': 0.5}, 'nonfinite': {'errors.l2': 'nan'}}
    """
    notes: dict[str, str] = {}
    clean = _clean(value, "", notes)
    if notes and isinstance(clean, dict):
        clean["nonfinite"] = {**(clean.get("nonfinite") or {}), **notes}
    elif notes and isinstance(clean, list):
        # a list of records: each record carries its own note
        for i, item in enumerate(value):
            if isinstance(item, Mapping):
                clean[i] = jsonable(item)
    return clean


def to_json(value: Any) -> str:
    return json.dumps(jsonable(value), sort_keys=True, allow_nan=False)


def reference_fingerprint(scene: str) -> str:
    """Content hash of the pinned reference file of ``scene`` (``references/pinned-SCENE.json``,
    the one file a run of the scene reads), or ``"none"`` when there is none."""
    from sphverify import pinned

    path = pinned.pinned_path(scene)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        return "none"
    return hashlib.sha256(data).hexdigest()[:16]


def method_fingerprint(method: str) -> str:
    """Hash of the source of a method registered by an entry point (the files of the package
    that provides it, :func:`sphverify.methods.plugins.plugin_source_files`); ``"built-in"``
    for the package's own methods, whose code is in :func:`code_fingerprint`."""
    from sphverify.methods import ADAPTERS

    if method in ADAPTERS:
        return "built-in"
    from sphverify.methods.plugins import plugin_source_files

    files = plugin_source_files(method)
    if not files:
        return "unknown"
    digest = hashlib.sha256()
    for path in files:
        digest.update(str(path).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def run_inputs(scene: str, method: str) -> dict[str, Any]:
    """What shapes a run's result beside its scene, method, resolution, parameters and options:
    the package's code, the method's code (entry points), the pinned reference file and the
    versions of Python and the numerical libraries."""
    versions = software_versions()
    return {"code": code_fingerprint(), "method_code": method_fingerprint(method),
            "reference_file": reference_fingerprint(scene),
            "versions": {name: versions.get(name, "absent") for name in _KEYED_VERSIONS}}


#: the software whose version is part of a run's key
_KEYED_VERSIONS = ("python", "numpy", "scipy", "fipy", "scikit-fem", "numba")


#: what names the reference a run is measured against (a computed one's seconds do not)
_REFERENCE_FIELDS = ("source", "file", "method", "n")


def run_key(scene: str, method: str, resolution: int, params: Mapping[str, Any],
            options: Mapping[str, Any], reference: Mapping[str, Any]) -> str:
    """The store key of a run: scene, method, resolution, scene parameters, method options,
    the reference its errors are measured against and :func:`run_inputs` (code, method code,
    reference file, library versions).

    ``reference`` is that reference as a run records it (:func:`sphverify.sweep.reference_source`;
    before it is solved :func:`sphverify.sweep.planned_reference`): ``{"source": "exact"}`` for
    a closed form, the pinned file, or the reference method and resolution of a run computed
    for it. Its source, file, method and resolution enter the key; a computed run's seconds
    do not. A preview's runs measured against a coarser reference than a full sweep's are so
    stored apart from the full sweep's."""
    against = {k: reference[k] for k in _REFERENCE_FIELDS if k in reference}
    text = to_json({"scene": scene, "method": method, "n": resolution, "params": params,
                    "options": options, "reference": against,
                    "inputs": run_inputs(scene, method)})
    return hashlib.sha256(text.encode()).hexdigest()


class StoreError(ValueError):
    """A results store that cannot be read or written; the message names the path and what to
    change."""


_AT = "pass another --store, or --no-store"


class ResultStore:
    """SQLite store of run records (plain JSON-able dicts), safe to interrupt.

    Opening it checks that the path is a usable store: a SQLite file (or none yet) that can be
    written. Otherwise a :class:`StoreError` names the path and what to change, before any run
    is computed; a file that is not a store is left untouched."""

    def __init__(self, path: str | Path = DEFAULT_STORE):
        self.path = Path(path)
        if self.path.is_dir():
            raise StoreError(f"store {self.path} is a directory, not a file: {_AT} "
                             f"(e.g. --store {self.path / 'sphverify.sqlite'})")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise StoreError(f"store {self.path}: cannot create its directory "
                             f"({err.strerror or err}): {_AT}") from None
        with self._db() as db:
            db.execute(_SCHEMA)
            db.execute(_VALUES_SCHEMA)
        self._check_writable()

    def _connect(self) -> sqlite3.Connection:
        return sqlite3.connect(self.path, timeout=60)

    @contextmanager
    def _db(self):
        """A connection (committed on leaving, rolled back on error) whose SQLite errors become
        a :class:`StoreError` naming the store."""
        try:
            db = self._connect()
        except sqlite3.Error as err:
            raise StoreError(f"store {self.path} cannot be opened ({err}): {_AT}") from None
        try:
            with db:
                yield db
        except sqlite3.DatabaseError as err:
            raise StoreError(self._explain(err)) from None
        finally:
            db.close()

    def _explain(self, err: sqlite3.DatabaseError) -> str:
        text = str(err)
        if "readonly" in text or "read-only" in text:
            return (f"store {self.path} is read-only ({text}): make it (and its directory) "
                    f"writable, {_AT}")
        if "not a database" in text or "malformed" in text:
            return (f"store {self.path} is not a sphverify results store ({text}); it is left "
                    f"untouched: move it aside, {_AT}")
        if "unable to open" in text:
            return (f"store {self.path} cannot be opened for writing ({text}): make its "
                    f"directory writable, {_AT}")
        return f"store {self.path}: {text}: {_AT}"

    def _check_writable(self) -> None:
        """Write and roll back one row, so a read-only store is refused now, not after the
        runs are computed (a schema that already exists is no write)."""
        db = None
        try:
            db = self._connect()
            db.execute("BEGIN IMMEDIATE")
            db.execute("INSERT OR REPLACE INTO stored_values VALUES ('', '', '', '', 0)")
            db.rollback()
        except sqlite3.DatabaseError as err:
            raise StoreError(self._explain(err)) from None
        finally:
            if db is not None:
                db.close()

    def _record(self, key: str, text: str) -> dict:
        try:
            record = json.loads(text)
        except ValueError as err:
            raise StoreError(f"store {self.path}: the stored run {key[:16]} is not valid JSON "
                             f"({err}): delete that row, {_AT}") from None
        if not isinstance(record, dict):
            raise StoreError(f"store {self.path}: the stored run {key[:16]} is a "
                             f"{type(record).__name__}, not a record: delete that row, {_AT}")
        return record

    def get(self, key: str) -> dict | None:
        with self._db() as db:
            row = db.execute("SELECT record FROM run_records WHERE key = ?",
                             (key,)).fetchone()
        return None if row is None else self._record(key, row[0])

    def put(self, key: str, record: Mapping[str, Any]) -> None:
        """Insert one finished run in a single transaction (all of it or nothing)."""
        with self._db() as db:
            db.execute(
                "INSERT OR REPLACE INTO run_records VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (key, record["scene"], record["method"], int(record["n"]),
                 to_json(record["params"]), to_json(record["options"]), to_json(record),
                 to_json(software_versions()),
                 time.time()),
            )
        # leaving the context commits; sqlite's journal makes the write atomic

    def count(self) -> int:
        with self._db() as db:
            return db.execute("SELECT COUNT(*) FROM run_records").fetchone()[0]

    def values(self) -> "StoredValues":
        """The stored values of the current code (:func:`stored`), to be read by a section
        wherever it runs (a pool's or a cluster's worker needs no access to the file)."""
        with self._db() as db:
            rows = db.execute("SELECT key, value FROM stored_values WHERE code = ?",
                              (code_fingerprint(),)).fetchall()
        return StoredValues(dict(rows))

    def put_values(self, new: Mapping[str, tuple[str, str]]) -> None:
        """Insert values computed by a section (key -> (name, JSON text)) in one transaction."""
        if not new:
            return
        with self._db() as db:
            db.executemany("INSERT OR REPLACE INTO stored_values VALUES (?, ?, ?, ?, ?)",
                           [(key, name, code_fingerprint(), text, time.time())
                            for key, (name, text) in new.items()])

    def count_values(self) -> int:
        with self._db() as db:
            return db.execute("SELECT COUNT(*) FROM stored_values").fetchone()[0]


def _plain(value: Any) -> Any:
    """``value`` as JSON's types, keeping non-finite floats (JSON's Infinity and NaN, which
    Python's json reads back), so that a stored value prints as the fresh one."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.floating, float)):
        return float(value)
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    if value is None or isinstance(value, (str, int, bool)):
        return value
    raise TypeError(f"a stored value must be JSON-able data, got {type(value).__name__}")


def value_json(value: Any) -> str:
    """A report section's value as the store keeps it: JSON with its non-finite floats kept
    (NaN and Infinity, which Python's json reads back), so that a stored value draws and
    prints as the fresh one."""
    return json.dumps(_plain(value))


class StoredValues:
    """The values a section reads (``known``, key -> JSON text) and those it computes now
    (``new``, key -> (name, JSON text)), which the report puts into its store."""

    def __init__(self, known: Mapping[str, str] | None = None):
        self.known = dict(known or {})
        self.new: dict[str, tuple[str, str]] = {}
        self.computed: list[str] = []  # names of the functions computed now, in call order

    def get(self, key: str) -> str | None:
        if key in self.new:
            return self.new[key][1]
        return self.known.get(key)

    def put(self, key: str, name: str, text: str) -> None:
        self.new[key] = (name, text)
        self.computed.append(name)


_ACTIVE: list[StoredValues] = []


@contextmanager
def using_values(values: StoredValues):
    """Within the block, :func:`stored` functions read and record their values in ``values``."""
    _ACTIVE.append(values)
    try:
        yield values
    finally:
        _ACTIVE.pop()


def stored(fn):
    """Keep ``fn``'s value (JSON-able data) under its name, arguments and the code fingerprint.

    Within :func:`using_values` a known value is returned without calling ``fn``; a new one is
    recorded. The arguments must be JSON-able too (they are the key)."""
    name = f"{fn.__module__}.{fn.__qualname__}"

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        values = _ACTIVE[-1] if _ACTIVE else None
        key = hashlib.sha256(json.dumps([name, _plain(list(args)), _plain(kwargs),
                                         code_fingerprint()], sort_keys=True).encode()
                             ).hexdigest()
        text = values.get(key) if values is not None else None
        if text is None:
            text = value_json(fn(*args, **kwargs))
            if values is not None:
                values.put(key, name, text)
        return json.loads(text)

    return wrapper
