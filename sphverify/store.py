"""Results store: one SQLite row per finished run, written atomically.

A run is keyed by scene, method, resolution, the resolved scene parameters, the resolved method
options and a fingerprint of the package's source, so a rerun skips what is done and a code change never reuses stale rows.
"""

from __future__ import annotations

import hashlib
import json
import platform
import sqlite3
import time
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["ResultStore", "run_key", "code_fingerprint", "software_versions", "DEFAULT_STORE"]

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
