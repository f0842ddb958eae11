"""A check of a self-contained HTML page, shared by the report's tests (stdlib html.parser)."""

from __future__ import annotations

from html.parser import HTMLParser


class _Page(HTMLParser):
    """Every element's id, the table of contents' links, the images' sources, the links to
    files (``<a href>`` that is not an anchor), every other attribute that can reference
    something (href, src, srcset, ...), the figures and the elements seen."""

    def __init__(self):
        super().__init__()
        self.ids: list[str] = []
        self.toc: list[str] = []
        self.images: list[str] = []
        self.references: list[str] = []
        self.files: list[str] = []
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
    viewer) are relative paths inside the page's folder."""
    parsed = _Page()
    parsed.feed(page)
    parsed.close()
    assert len(parsed.ids) == len(set(parsed.ids)), "repeated ids"
    assert parsed.toc, "no table of contents"
    for link in parsed.toc:
        assert link.startswith("#") and link[1:] in parsed.ids, link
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
