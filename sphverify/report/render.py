"""Markdown for reading in a repository, and a self-contained HTML page with embedded figures."""

from __future__ import annotations

import base64
import re
from pathlib import Path

import markdown

__all__ = ["table", "to_html", "slug"]

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 60rem; margin: 2rem auto; padding: 0 1rem;
       line-height: 1.45; color: #222; }
/* a table fits its column: cells wrap (at spaces, else anywhere) rather than hide columns */
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.8rem; width: 100%; }
th, td { border: 1px solid #bbb; padding: 0.2rem 0.4rem; text-align: right;
         overflow-wrap: anywhere; }
th { background: #eee; }
img { max-width: 100%; }
code { background: #f3f3f3; padding: 0 0.2rem; }
.pass { color: #070; font-weight: bold; } .fail { color: #b00; font-weight: bold; }
.stalled { color: #a60; font-weight: bold; }
.predicted { color: #850; font-weight: bold; } .observed { color: #555; }
"""


#: the verdict of a table cell -> its colour class
_CLASS = {"PASS": "pass", "FAIL": "fail", "confirmed": "predicted", "refuted": "predicted",
          "predicted failure, confirmed": "predicted", "predicted failure, refuted": "predicted",
          "observed": "observed", "stalled": "stalled"}


def slug(title: str) -> str:
    """A heading's anchor as GitHub makes it (lower case, punctuation dropped, each space a
    hyphen); the HTML uses the same, so one link works in both."""
    kept = re.sub(r"[^\w\- ]", "", title.strip().lower())
    return kept.replace(" ", "-")


def table(header: list[str], rows: list[list]) -> str:
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _embed(match: re.Match, base: Path) -> str:
    src = match.group(1)
    path = base / src
    if not path.is_file():
        raise FileNotFoundError(f"report figure {path} is missing")
    data = base64.b64encode(path.read_bytes()).decode()
    return f'src="data:image/png;base64,{data}"'


def to_html(text: str, base: Path, title: str) -> str:
    """Render the report's markdown to one HTML page with every figure embedded."""
    body = markdown.markdown(text, extensions=["tables", "fenced_code", "toc"],
                             extension_configs={"toc": {"slugify": lambda v, sep: slug(v)}})
    body = re.sub(r'src="([^"]+\.png)"', lambda m: _embed(m, base), body)
    body = re.sub(r"<td>(PASS|FAIL|stalled|predicted failure, [a-z]+|confirmed|refuted|observed)"
                  r"(\b[^<]*)</td>", lambda m: f'<td class="{_CLASS[m.group(1)]}">'
                  f"{m.group(1)}{m.group(2)}</td>", body)
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{title}</title><style>{_STYLE}</style></head><body>\n{body}\n"
            f"</body></html>\n")
