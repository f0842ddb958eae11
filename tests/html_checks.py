"""Checks of the report's pages, shared by the report's tests: a self-contained HTML page
(stdlib html.parser) and the links of a Markdown report."""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path


class _Page(HTMLParser):
    """Every element's id, the table of contents' links, the images' sources, the links to
    files (``<a href>`` that is not an anchor), the links to anchors of the page, every other
    attribute that can reference something (href, src, srcset, ...), the figures and the
    elements seen."""

    def __init__(self):
        super().__init__()
        self.ids: list[str] = []
        self.toc: list[str] = []
        self.images: list[str] = []
        self.references: list[str] = []
        self.files: list[str] = []
        self.anchors: list[str] = []
        self.tags: set[str] = set()
        self.figures = 0
        self.in_toc = False
        self.style = ""
        self._in_style = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.add(tag)
        if "id" in attrs:
            self.ids.append(attrs["id"])
        if tag == "nav" and attrs.get("id") == "contents":
            self.in_toc = True
        if tag == "a" and self.in_toc:
            self.toc.append(attrs.get("href", ""))
        if tag == "img":
            self.images.append(attrs.get("src", ""))
        if tag == "figure":
            self.figures += 1
        if tag == "style":
            self._in_style = True
        for key in ("href", "src", "srcset", "action", "data", "poster", "background"):
            if tag == "a" and key == "href" and not attrs.get(key, "#").startswith("#"):
                self.files.append(attrs[key])
            elif tag == "a" and key == "href" and key in attrs:
                self.anchors.append(attrs[key])
            elif key in attrs and not (tag == "img" and key == "src"):
                self.references.append(attrs[key])
        if "style" in attrs:
            self.style += attrs["style"]

    def handle_endtag(self, tag):
        if tag == "nav":
            self.in_toc = False
        if tag == "style":
            self._in_style = False

    def handle_data(self, data):
        if self._in_style:
            self.style += data


def check_self_contained(page: str) -> _Page:
    """Parse a report page: every table-of-contents link ``#x`` resolves to an element with
    ``id="x"``, ids are unique, every figure is an embedded ``data:`` image (PNG or GIF),
    nothing loads from outside the page, and the links to files (a figure's PDF, a run's
    viewer) are relative paths inside the page's folder; every link ``#x`` of the page goes to
    an element with ``id="x"``."""
    parsed = _Page()
    parsed.feed(page)
    parsed.close()
    assert len(parsed.ids) == len(set(parsed.ids)), "repeated ids"
    assert parsed.toc, "no table of contents"
    for link in parsed.toc:
        assert link.startswith("#") and link[1:] in parsed.ids, link
    for link in parsed.anchors:
        assert link[1:] in parsed.ids, f"the link {link} goes to no element of the page"
    assert parsed.figures == len(parsed.images)
    assert all(src.startswith(("data:image/png;base64,", "data:image/gif;base64,"))
               for src in parsed.images)
    assert all(ref.startswith("#") for ref in parsed.references), parsed.references
    for link in parsed.files:
        assert ":" not in link and not link.startswith("/") and ".." not in link.split("/"), \
            link
    assert "url(" not in parsed.style and "@import" not in parsed.style
    assert not parsed.tags & {"link", "script", "iframe", "object", "embed", "base"}
    return parsed


MARKDOWN_LINK = re.compile(r"(?<!!)\[[^\[\]]*\]\(([^()\s]+)\)")


def markdown_links(text: str, folder: Path) -> list[str]:
    """The links of a Markdown report (not its images, none in code), each checked: a
    relative path to a file inside ``folder``, never an anchor (Markdown has none of the HTML
    page's)."""
    links = MARKDOWN_LINK.findall(re.sub(r"`[^`]+`", "", text))   # no link inside code
    for link in links:
        assert not link.startswith("#"), f"{link}: an anchor of the HTML page in Markdown"
        assert ":" not in link and not link.startswith("/") and ".." not in link.split("/"), \
            link
        assert (folder / link).is_file(), f"{link} is no file of {folder}"
    return links
