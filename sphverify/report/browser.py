"""Check the HTML report in a headless browser: on every page every figure loads and shows
something, the page does not scroll sideways at a given window width, and no table is wider
than its column.

    python -m sphverify.report.browser reports/index.html [--width 1280]

loads the index page and every page its links reach (the section pages), and prints one JSON
object, ``{"width", "pages", "ok"}``, with one measurement per page: ``{"page",
"page_width", "images", "broken", "empty", "tables", "wide_tables", "ok"}``. It exits 1 when
a page is wider than the window, a figure did not load (``broken``) or is one colour
throughout (``empty``: nothing drawn), a table is wider than its column (a hidden column), or
a linked page is missing (``"missing": true``). It needs Chromium (``chromium`` or
``chromium-browser`` on the PATH; Debian: ``apt-get install chromium``): each page is copied
with a small script appended that measures it once loaded (its figures read from the page's
own folder), and Chromium's ``--dump-dom`` returns the measurement.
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

__all__ = ["browser", "check_html", "check_report"]

_MEASURE = """
<script>
// a figure that loaded but is one colour throughout shows nothing
function blank(image) {
  const canvas = document.createElement('canvas');
  canvas.width = image.naturalWidth;
  canvas.height = image.naturalHeight;
  const context = canvas.getContext('2d');
  context.drawImage(image, 0, 0);
  const pixels = new Uint32Array(
    context.getImageData(0, 0, canvas.width, canvas.height).data.buffer);
  return pixels.every(pixel => pixel === pixels[0]);
}
window.addEventListener('load', () => {
  const images = [...document.images];
  const loaded = images.filter(i => i.complete && i.naturalWidth > 0);
  const out = document.createElement('pre');
  out.id = 'sphverify-check';
  out.textContent = JSON.stringify({
    page_width: document.documentElement.scrollWidth,
    window_width: window.innerWidth,
    images: images.length,
    broken: images.length - loaded.length,
    empty: loaded.filter(blank).length,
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
    """Load the page ``path`` in headless Chromium at ``width`` px and measure it (see
    module)."""
    path = Path(path).resolve()
    if not path.is_file():
        raise FileNotFoundError(f"no HTML report at {path}")
    executable = browser()
    if executable is None:
        raise FileNotFoundError("Chromium is not installed (chromium or chromium-browser)")
    html = path.read_text()
    if "</body>" not in html:
        raise ValueError(f"{path} has no </body>: not a report page")
    # the copy reads its figures from the page's folder; reading their pixels (the empty
    # check) from a file:// page needs --allow-file-access-from-files
    base = f'<base href="{path.parent.as_uri()}/">'
    html = re.sub(r"<head[^>]*>|<body[^>]*>", lambda m: m.group(0) + base, html, count=1)
    with tempfile.TemporaryDirectory() as tmp:
        page = Path(tmp) / path.name
        page.write_text(html.replace("</body>", _MEASURE + "</body>", 1))
        result = subprocess.run(
            [executable, "--headless", "--no-sandbox", "--disable-gpu",
             "--allow-file-access-from-files", f"--window-size={width},900",
             "--virtual-time-budget=10000", f"--user-data-dir={tmp}/profile", "--dump-dom",
             page.as_uri()],
            capture_output=True, text=True, timeout=timeout)
    found = re.search(r'<pre id="sphverify-check">([^<]*)</pre>', result.stdout)
    if found is None:
        raise RuntimeError(f"Chromium returned no measurement (exit {result.returncode}): "
                           f"{result.stderr.strip()[-300:]}")
    measured = json.loads(found.group(1))
    measured["width"] = width
    measured["ok"] = (measured["page_width"] <= width and measured["broken"] == 0
                      and measured["empty"] == 0 and measured["wide_tables"] == 0)
    return measured


def linked_pages(index: Path) -> list[Path]:
    """``index`` and every local HTML page its links reach, directly or through another page
    (a report's section pages), in the order first linked."""
    pages, queue = [], [Path(index).resolve()]
    while queue:
        page = queue.pop(0)
        if page in pages:
            continue
        pages.append(page)
        if page.is_file():
            # local pages only: a web address has a colon, an anchor on this page no path
            for target in re.findall(r'href="([^"#:]+\.html)(?:#[^"]*)?"', page.read_text()):
                queue.append((page.parent / target).resolve())
    return pages


def check_report(index: Path, width: int = 1280, timeout: float = 120.0) -> dict:
    """:func:`check_html` on every page of the report whose index page is ``index``
    (:func:`linked_pages`); a linked page that is missing is a failed page."""
    index = Path(index).resolve()
    if not index.is_file():
        raise FileNotFoundError(f"no HTML report at {index}")
    measured = []
    for page in linked_pages(index):
        name = page.relative_to(index.parent).as_posix() \
            if page.is_relative_to(index.parent) else str(page)
        if page.is_file():
            measured.append({"page": name, **check_html(page, width, timeout)})
        else:
            measured.append({"page": name, "missing": True, "ok": False})
    return {"width": width, "pages": measured, "ok": all(m["ok"] for m in measured)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sphverify.report.browser",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("page", type=Path, help="the report's index page")
    parser.add_argument("--width", type=int, default=1280)
    args = parser.parse_args(argv)
    try:
        measured = check_report(args.page, args.width)
    except (OSError, ValueError, RuntimeError, subprocess.TimeoutExpired) as err:
        print(f"sphverify: error: {err}", file=sys.stderr)
        return 2
    print(json.dumps(measured))
    return 0 if measured["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
