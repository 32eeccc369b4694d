"""Markdown for reading in a repository, and HTML pages for reading in a browser: an index
(the header, the contents and the summary) and one page per section (or per subsection, for a
paged section), the figures referenced where they are, in ``fig/``."""

from __future__ import annotations

import re
from pathlib import Path

import markdown

__all__ = ["table", "html_pages", "write_html", "slug"]

_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 60rem; margin: 2rem auto; padding: 0 1rem;
       line-height: 1.45; color: #222; }
/* a table fits its column: cells wrap (at spaces, else anywhere) rather than hide columns */
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.8rem; width: 100%; }
th, td { border: 1px solid #bbb; padding: 0.2rem 0.4rem; text-align: right;
         overflow-wrap: anywhere; }
th { background: #eee; }
img { max-width: 100%; }
nav { margin: 1rem 0; padding: 0.3rem 0; border-top: 1px solid #ddd;
      border-bottom: 1px solid #ddd; font-size: 0.9rem; }
nav a { margin-right: 1.5rem; }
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


#: the top-level sections (``## ``) the index page holds; every other one is a page of its own
INDEX_SECTIONS = ("contents", "summary")


def html_pages(text: str, base: Path, title: str,
               paged: tuple[str, ...] = ()) -> dict[str, str]:
    """The report's markdown as HTML pages, keyed by their path in the report's folder
    ``base``: ``index.html`` with the header, the contents and the summary, and
    ``sections/<anchor>.html`` for every other top-level section, with links to the contents
    and to the previous and next pages at its top and bottom. A section whose anchor is in
    ``paged`` keeps its introduction and a list of its subsections (``###``), and each
    subsection is a page of its own after it, its heading the page's.

    The markdown is rendered once, so every heading keeps the one anchor it has in the
    markdown; a link to an anchor goes to the page that holds it. Figures are referenced by
    relative path (a missing one raises ``FileNotFoundError``).
    """
    body = markdown.markdown(text, extensions=["tables", "fenced_code", "toc"],
                             extension_configs={"toc": {"slugify": lambda v, sep: slug(v)}})
    for src in re.findall(r'src="([^":]+\.png)"', body):
        if not (base / src).is_file():
            raise FileNotFoundError(f"report figure {base / src} is missing")
    body = re.sub(r"<td>(PASS|FAIL|stalled|predicted failure, [a-z]+|confirmed|refuted|observed)"
                  r"(\b[^<]*)</td>", lambda m: f'<td class="{_CLASS[m.group(1)]}">'
                  f"{m.group(1)}{m.group(2)}</td>", body)
    # the index (what comes before the first section, the contents and the summary), then
    # a page per section in the report's order: (path, heading, html)
    chunks = re.split(r'(?=<h2 id=")', body)
    index, sections = chunks[0], []
    for chunk in chunks[1:]:
        anchor, heading = re.match(r'<h2 id="([^"]+)">(.*?)</h2>', chunk).groups()
        if anchor in INDEX_SECTIONS:
            index += chunk
        elif anchor in paged:
            sections += _paged(anchor, heading, chunk)
        else:
            sections.append((f"sections/{anchor}.html", _text(heading), chunk))
    pages = [("index.html", title, index), *sections]
    page_of = {anchor: path for path, _, html in pages
               for anchor in re.findall(r'\bid="([^"]+)"', html)}
    written = {}
    for number, (path, heading, html) in enumerate(pages):
        html = _relink(html, path, page_of)
        if number > 0:
            nav = _nav(pages, number)
            html = f"{nav}\n{html}\n{nav}"
            heading = f"{heading} - {title}"
        written[path] = _document(heading, html)
    return written


def _text(heading: str) -> str:
    return re.sub(r"<[^>]+>", "", heading)


def _paged(anchor: str, heading: str, chunk: str) -> list[tuple[str, str, str]]:
    """A section's introduction with a list of its subsections, then a page per subsection
    (its ``<h3>`` made the page's ``<h2>``, with the same anchor)."""
    parts = re.split(r'(?=<h3 id=")', chunk)
    pages, items = [], []
    for part in parts[1:]:
        sub, sub_heading = re.match(r'<h3 id="([^"]+)">(.*?)</h3>', part).groups()
        pages.append((f"sections/{sub}.html", _text(sub_heading),
                      re.sub(r"^<h3 (.*?)</h3>", r"<h2 \1</h2>", part)))
        items.append(f'<li><a href="#{sub}">{sub_heading}</a></li>')
    listing = "<ul>\n" + "\n".join(items) + "\n</ul>\n" if items else ""
    return [(f"sections/{anchor}.html", _text(heading), parts[0] + listing), *pages]


def write_html(text: str, out: Path, title: str, paged: tuple[str, ...] = ()) -> Path:
    """Write :func:`html_pages` into the report's folder ``out`` (pages of sections that are no
    longer in the report removed); the index page's path."""
    pages = html_pages(text, out, title, paged)
    sections = out / "sections"
    sections.mkdir(parents=True, exist_ok=True)
    for old in sections.glob("*.html"):
        old.unlink()
    for path, html in pages.items():
        (out / path).write_text(html)
    return out / "index.html"


def _relink(html: str, path: str, page_of: dict[str, str]) -> str:
    """Links and figures of the page at ``path`` relative to it: an anchor on another page
    points to that page (a section's own heading to the page alone), a file of the report's
    folder (``fig/...``) gets the page's way up to the folder; web addresses stay."""
    up = "../" * path.count("/")

    def relative(match: re.Match) -> str:
        attribute, target = match.groups()
        if target.startswith("#"):
            anchor = target[1:]
            where = page_of.get(anchor, path)
            if where == path:
                return match.group(0)
            target = up + where + ("" if where == f"sections/{anchor}.html" else target)
        elif not re.match(r"[a-z]+:|/", target):
            target = up + target
        return f'{attribute}="{target}"'

    return re.sub(r'\b(href|src)="([^"]*)"', relative, html)


def _nav(pages: list[tuple[str, str, str]], number: int) -> str:
    """The links of section page ``number``: the contents, the previous and the next section."""
    links = ['<a href="../index.html#contents">Contents</a>']
    if number > 1:
        path, heading, _ = pages[number - 1]
        links.append(f'<a href="../{path}">&larr; {heading}</a>')
    if number + 1 < len(pages):
        path, heading, _ = pages[number + 1]
        links.append(f'<a href="../{path}">{heading} &rarr;</a>')
    return "<nav>" + "".join(links) + "</nav>"


def _document(title: str, body: str) -> str:
    return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{title}</title><style>{_STYLE}</style></head><body>\n{body}\n"
            f"</body></html>\n")
