"""A :class:`~quadpayload.study.document.Document` as Markdown and as one self-contained HTML
page, through the Jinja2 templates of ``study/templates`` (HTML autoescaped; figures embedded
as base64 ``data:`` URIs, each with its anchor, the style inline, nothing loaded from outside
the page; links go to anchors of the page, to the figures shown in it, or to files of the study
folder: a figure's PDF, a run's viewer; wide tables scroll sideways in a box of their own), and
the marked blocks of a text file (README, docs) that a generator owns.

Templates: ``report.md.j2`` / ``report.html.j2`` (a document), ``blocks.md.j2`` /
``blocks.html.j2`` (one block each), ``fragment.md.j2`` (blocks outside a document).
"""

from __future__ import annotations

import base64
import functools
import re
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import jinja2
from markupsafe import Markup, escape

from quadpayload.study.document import Block, Document, figure_anchor

# the inline marks: a code span (its text taken as it is), a link [text](target)
_CODE = re.compile(r"(`[^`]+`)")
_LINK = re.compile(r"\[([^\[\]]+)\]\((#[A-Za-z0-9_-]+|[A-Za-z0-9_][A-Za-z0-9_./-]*)\)")


def _md_text(text: object) -> str:
    """Text for Markdown: a link to an anchor of the HTML page becomes its text (Markdown
    has no such anchors); links to files stay."""
    # split() puts the code spans at the odd places
    return "".join(p if k % 2 else _LINK.sub(lambda m: m[1] if m[2].startswith("#") else m[0], p)
                   for k, p in enumerate(_CODE.split(str(text))))


def _md_cell(text: object) -> str:
    """A table cell's text for Markdown: ``|`` escaped, on one line."""
    return _md_text(text).replace("|", "\\|").replace("\n", " ")


def _inline_html(text: object, figures: Mapping[str, object] | None = None) -> Markup:
    """Text with its inline marks (```code```, ``**strong**``, ``[text](target)``) as HTML,
    everything escaped; a link to one of ``figures`` (paths of the figures the page shows)
    goes to that figure's anchor."""
    def a(m: re.Match) -> str:
        href = f"#{figure_anchor(m[2])}" if figures and m[2] in figures else m[2]
        return f'<a href="{href}">{m[1]}</a>'

    out = []
    for k, part in enumerate(_CODE.split(str(text))):
        if k % 2:
            out.append(f"<code>{escape(part[1:-1])}</code>")
            continue
        part = str(escape(part))
        part = re.sub(r"\*\*([^*]+)\*\*", r"<strong>\1</strong>", part)
        out.append(_LINK.sub(a, part))
    return Markup("".join(out))


@functools.cache
def environment() -> jinja2.Environment:
    """The templates' environment: autoescape for ``*.html.j2``, undefined names refused."""
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("quadpayload.study", "templates"),
        autoescape=jinja2.select_autoescape(enabled_extensions=("html.j2",),
                                            default_for_string=False, default=False),
        undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    env.filters["md_cell"] = _md_cell
    env.filters["md_text"] = _md_text
    env.filters["inline"] = _inline_html
    return env


def _one_newline(text: str) -> str:
    return text.rstrip("\n") + "\n"


def markdown(doc: Document) -> str:
    """The document as Markdown (figures linked, relative to the study folder)."""
    return _one_newline(environment().get_template("report.md.j2").render(doc=doc))


def markdown_blocks(blocks: Sequence[Block]) -> str:
    """Blocks as Markdown, a blank line between them (for a marked block of a file)."""
    return _one_newline(environment().get_template("fragment.md.j2").render(blocks=blocks))


IMAGE_TYPES = {".png": "image/png", ".gif": "image/gif"}


def data_uri(path: Path) -> str | None:
    """A PNG or GIF file as a ``data:`` URI (None when it cannot be read)."""
    try:
        data = base64.b64encode(path.read_bytes()).decode("ascii")
    except OSError:
        return None
    return f"data:{IMAGE_TYPES.get(path.suffix.lower(), 'image/png')};base64,{data}"


def html(doc: Document, base_dir: str | Path, title: str) -> str:
    """The document as one self-contained page; the figures are read from ``base_dir``, and a
    figure links its PDF where that file is there."""
    base = Path(base_dir)
    images = {f.path: data_uri(base / f.path) for f in doc.figures()}
    pdfs = {f.path: f.pdf if f.pdf and (base / f.pdf).is_file() else None
            for f in doc.figures()}
    page = environment().get_template("report.html.j2").render(doc=doc, images=images,
                                                               pdfs=pdfs, title=title)
    return _one_newline(page)


# --- marked blocks of a text file ----------------------------------------------------------------

def markers(name: str) -> tuple[str, str]:
    return f"<!-- {name}:start -->", f"<!-- {name}:end -->"


def replace_block(text: str, name: str, content: str) -> str:
    """``text`` with the lines between the markers ``<!-- name:start -->`` and
    ``<!-- name:end -->`` replaced by ``content`` (ValueError when the markers are missing)."""
    start, end = markers(name)
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"the markers {start} ... {end} are missing")
    return text[:i + len(start)] + "\n" + _one_newline(content) + text[j:]


def update_block(path: Path, name: str, content: str, *, check: bool = False) -> int:
    """Rewrite the block ``name`` of the file ``path`` with ``content``; with ``check`` only
    compare. Returns an exit code: 0 current (or rewritten), 1 out of date, 2 no markers."""
    text = path.read_text(encoding="utf-8")
    try:
        new = replace_block(text, name, content)
    except ValueError as exc:
        print(f"{path}: {exc}", file=sys.stderr)
        return 2
    if new == text:
        return 0
    if check:
        print(f"{path}: the {name} block is out of date", file=sys.stderr)
        return 1
    path.write_text(new, encoding="utf-8")
    return 0


def update_blocks_main(argv: Sequence[str] | None, prog: str, description: str, what: str,
                       blocks: Callable[[Path], dict[str, Callable[[], str]]]) -> int:
    """The command line of a generator of README blocks: ``prog FOLDER [--check] [--readme
    README.md]`` rewrites (or checks) the blocks ``blocks(FOLDER)`` gives, name -> a function
    of the content, that the file has markers for. Exit codes: 0 current or rewritten, 1 out of
    date, 2 a missing file, or a file without any of the markers."""
    import argparse

    p = argparse.ArgumentParser(prog=prog, description=description)
    p.add_argument("folder", type=Path, metavar="DIR", help=what)
    p.add_argument("--readme", type=Path, default=Path("README.md"), help="default: README.md")
    p.add_argument("--check", action="store_true",
                   help="only check that the blocks are current (exit 1 if not)")
    args = p.parse_args(argv)
    try:
        text = args.readme.read_text(encoding="utf-8")
    except OSError as exc:
        print(f"{args.readme}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    wanted = {name: make for name, make in blocks(args.folder).items()
              if markers(name)[0] in text}
    if not wanted:
        names = ", ".join(markers(name)[0] for name in blocks(args.folder))
        print(f"{args.readme}: none of the markers {names}", file=sys.stderr)
        return 2
    try:
        content = {name: make() for name, make in wanted.items()}
    except OSError as exc:
        print(f"{args.folder}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    return max(update_block(args.readme, name, block, check=args.check)
               for name, block in content.items())
