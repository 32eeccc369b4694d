"""Check the HTML report in a headless browser: every figure loads, the page does not
scroll sideways at a given window width, and no table is wider than its column.

    python -m sphverify.report.browser reports/index.html [--width 1280]

prints one JSON object, ``{"width", "page_width", "images", "broken", "tables",
"wide_tables", "ok"}``, and exits 1 when the page is wider than the window, a figure did not
load or a table is wider than its column (a hidden column). It needs Chromium (``chromium`` or
``chromium-browser`` on the PATH; Debian: ``apt-get install chromium``): the page is copied with
a small script appended that measures it once loaded, and Chromium's ``--dump-dom`` returns
the measurement.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

__all__ = ["browser", "check_html"]

_MEASURE = """
<script>
window.addEventListener('load', () => {
  const images = [...document.images];
  const out = document.createElement('pre');
  out.id = 'sphverify-check';
  out.textContent = JSON.stringify({
    page_width: document.documentElement.scrollWidth,
    window_width: window.innerWidth,
    images: images.length,
    broken: images.filter(i => !(i.complete && i.naturalWidth > 0)).length,
    tables: document.querySelectorAll('table').length,
    wide_tables: [...document.querySelectorAll('table')].filter(
      t => t.scrollWidth > t.parentElement.clientWidth + 1 ||
           t.getBoundingClientRect().width > t.parentElement.clientWidth + 1).length});
  document.body.appendChild(out);
});
</script>
"""


def browser() -> str | None:
    """The Chromium executable on the PATH, or None."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def check_html(path: Path, width: int = 1280, timeout: float = 120.0) -> dict:
    """Load ``path`` in headless Chromium at ``width`` px and measure it (see module)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no HTML report at {path}")
    executable = browser()
    if executable is None:
        raise FileNotFoundError("Chromium is not installed (chromium or chromium-browser)")
    html = path.read_text()
    if "</body>" not in html:
        raise ValueError(f"{path} has no </body>: not a report page")
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / path.name
        page.write_text(html.replace("</body>", _MEASURE + "</body>", 1))
        result = subprocess.run(
            [executable, "--headless", "--no-sandbox", "--disable-gpu",
             f"--window-size={width},900", "--virtual-time-budget=10000",
             f"--user-data-dir={tmp}/profile", "--dump-dom", page.as_uri()],
            capture_output=True, text=True, timeout=timeout)
    found = re.search(r'<pre id="sphverify-check">([^<]*)</pre>', result.stdout)
    if found is None:
        raise RuntimeError(f"Chromium returned no measurement (exit {result.returncode}): "
                           f"{result.stderr.strip()[-300:]}")
    measured = json.loads(found.group(1))
    measured["width"] = width
    measured["ok"] = (measured["page_width"] <= width and measured["broken"] == 0
                      and measured["wide_tables"] == 0)
    return measured


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sphverify.report.browser",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("page", type=Path)
    parser.add_argument("--width", type=int, default=1280)
    args = parser.parse_args(argv)
    try:
        measured = check_html(args.page, args.width)
    except (OSError, ValueError, RuntimeError, subprocess.TimeoutExpired) as err:
        print(f"sphverify: error: {err}", file=sys.stderr)
        return 2
    print(json.dumps(measured))
    return 0 if measured["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
