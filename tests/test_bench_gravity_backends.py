"""benchmarks/bench_gravity_backends.py's ``--quick`` path on the FMM alone (pytreegrav's
jitclass compiles for 30-45 s in every fresh process, past this suite's budget)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_quick_fmm_run_matches_the_direct_sum(tmp_path):
    pytest.importorskip("fmm3dpy")
    out = tmp_path / "gravity.json"
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_gravity_backends.py"),
                           "--quick", "--backends", "fmm3d", "--threads", "1", "--json", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=120, env=env,
                          check=False)
    assert done.returncode == 0, done.stderr
    [row] = json.loads(out.read_text())["figures"]
    assert "error" not in row
    assert (row["backend"], row["N"], row["law"], row["eps"]) == ("fmm3d", 2000, "point", 1e-3)
    # the FMM asked for 1e-3 against an independent O(N^2) sum of the same point masses: a
    # sign or 4 pi slip in the conversion would miss by order one, and fmm3dpy's error
    # guarantee is relative to the field, so 1e-3 bounds the rms miss
    assert row["a rms"] < 1e-3 and row["phi rms"] < 1e-3
    assert row["1 thr s"] > 0 and row["startup 1 thr s"] > 0
