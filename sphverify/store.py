"""Results store: one SQLite row per finished run, written atomically.

A run is keyed by scene, method, resolution, the resolved scene parameters, the resolved method
options and a fingerprint of the package's source, so a rerun skips what is done and a code change never reuses stale rows.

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
import platform
import sqlite3
import time
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["ResultStore", "run_key", "code_fingerprint", "software_versions", "DEFAULT_STORE",
           "StoredValues", "stored", "using_values"]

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


def _jsonable(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if np.isfinite(v) else repr(v)  # JSON has no inf/nan
    if isinstance(value, np.integer):
        return int(value)
    return value


def to_json(value: Any) -> str:
    return json.dumps(_jsonable(value), sort_keys=True)


def run_key(scene: str, method: str, resolution: int, params: Mapping[str, Any],
            options: Mapping[str, Any]) -> str:
    """The store key of a run: scene, method, resolution, scene parameters, method options
    and the code fingerprint."""
    text = to_json({"scene": scene, "method": method, "n": resolution, "params": params,
                    "options": options, "code": code_fingerprint()})
    return hashlib.sha256(text.encode()).hexdigest()


class ResultStore:
    """SQLite store of run records (plain JSON-able dicts), safe to interrupt."""

    def __init__(self, path: str | Path = DEFAULT_STORE):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self._connect() as db:
            db.execute(_SCHEMA)
            db.execute(_VALUES_SCHEMA)

    def _connect(self) -> sqlite3.Connection:
        return sqlite3.connect(self.path, timeout=60)

    def get(self, key: str) -> dict | None:
        with self._connect() as db:
            row = db.execute("SELECT record FROM run_records WHERE key = ?",
                             (key,)).fetchone()
        return None if row is None else json.loads(row[0])

    def put(self, key: str, record: Mapping[str, Any]) -> None:
        """Insert one finished run in a single transaction (all of it or nothing)."""
        with self._connect() as db:
            db.execute(
                "INSERT OR REPLACE INTO run_records VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (key, record["scene"], record["method"], int(record["n"]),
                 to_json(record["params"]), to_json(record["options"]), to_json(record),
                 to_json(software_versions()),
                 time.time()),
            )
        # leaving the context commits; sqlite's journal makes the write atomic

    def count(self) -> int:
        with self._connect() as db:
            return db.execute("SELECT COUNT(*) FROM run_records").fetchone()[0]

    def values(self) -> "StoredValues":
        """The stored values of the current code (:func:`stored`), to be read by a section
        wherever it runs (a pool's or a cluster's worker needs no access to the file)."""
        with self._connect() as db:
            rows = db.execute("SELECT key, value FROM stored_values WHERE code = ?",
                              (code_fingerprint(),)).fetchall()
        return StoredValues(dict(rows))

    def put_values(self, new: Mapping[str, tuple[str, str]]) -> None:
        """Insert values computed by a section (key -> (name, JSON text)) in one transaction."""
        if not new:
            return
        with self._connect() as db:
            db.executemany("INSERT OR REPLACE INTO stored_values VALUES (?, ?, ?, ?, ?)",
                           [(key, name, code_fingerprint(), text, time.time())
                            for key, (name, text) in new.items()])

    def count_values(self) -> int:
        with self._connect() as db:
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
            text = json.dumps(_plain(fn(*args, **kwargs)))
            if values is not None:
                values.put(key, name, text)
        return json.loads(text)

    return wrapper
