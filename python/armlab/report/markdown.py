"""Markdown (the errata) to HTML for the page, by markdown-it-py (CommonMark with pipe tables).

What the page adds to CommonMark: headings get ids (prefixed, made unique) and can be demoted, raw
HTML is escaped, links keep their text and show their target in parentheses unless they point
inside the page (the page links to nothing outside itself), numeric table cells are right-aligned
and a table whose header cells are all empty has no header row.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

from markdown_it import MarkdownIt
from markdown_it.renderer import RendererHTML
from markdown_it.rules_core import StateCore
from markdown_it.token import Token
from markdown_it.utils import EnvType, OptionsDict

from armlab.report.format import esc, slug, strip_tags

__all__ = ["markdown_to_html"]

_NUMERIC = re.compile(r"[-+]?[\d.]+(e[-+]?\d+)?( ?%)?")


def _is_numeric(text: str) -> bool:
    """A table cell that shows a number (right-aligned on the page)."""
    return len(text) <= 16 and _NUMERIC.fullmatch(text.strip()) is not None


def _drop_empty_table_heads(state: StateCore) -> None:
    """Removes the header row of every table whose header cells are all empty."""
    tokens, out, i = state.tokens, [], 0
    while i < len(tokens):
        if tokens[i].type == "thead_open":
            end = next(j for j in range(i, len(tokens)) if tokens[j].type == "thead_close")
            if all(not t.content.strip() for t in tokens[i:end] if t.type == "inline"):
                i = end + 1
                continue
        out.append(tokens[i])
        i += 1
    state.tokens = out


class _PageRenderer(RendererHTML):
    """CommonMark's HTML with the page's headings, links, tables and line breaks."""

    def heading_open(self, tokens: Sequence[Token], idx: int, options: OptionsDict, env: EnvType):
        ident = tokens[idx].attrGet("id")
        return f'<{tokens[idx].tag} id="{esc(ident)}">'

    def link_open(self, tokens: Sequence[Token], idx: int, options: OptionsDict, env: EnvType):
        href = str(tokens[idx].attrGet("href") or "")
        env.setdefault("links", []).append(href)
        return f'<a href="{esc(href)}">' if href.startswith("#") else ""

    def link_close(self, tokens: Sequence[Token], idx: int, options: OptionsDict, env: EnvType):
        href = env["links"].pop()
        return "</a>" if href.startswith("#") else f" ({esc(href)})"

    def table_open(self, tokens: Sequence[Token], idx: int, options: OptionsDict, env: EnvType):
        return '<div class="table-wrap"><table class="md">'

    def table_close(self, tokens: Sequence[Token], idx: int, options: OptionsDict, env: EnvType):
        return "</table></div>\n"

    def th_open(self, tokens: Sequence[Token], idx: int, options: OptionsDict, env: EnvType):
        return "<th>"

    def td_open(self, tokens: Sequence[Token], idx: int, options: OptionsDict, env: EnvType):
        return '<td class="num">' if _is_numeric(tokens[idx + 1].content) else "<td>"

    def softbreak(self, tokens: Sequence[Token], idx: int, options: OptionsDict, env: EnvType):
        return " "


def _parser() -> MarkdownIt:
    md = MarkdownIt("commonmark", {"html": False}, renderer_cls=_PageRenderer).enable("table")
    md.core.ruler.push("drop_empty_table_heads", _drop_empty_table_heads)
    return md


_MD = _parser()


def _name_headings(
    tokens: list[Token], md: MarkdownIt, env: dict[str, Any], id_prefix: str, shift: int
) -> list[tuple[int, str, str]]:
    """Gives each heading its level (demoted by ``shift``, at most 6) and a unique id; returns
    ``(level, id, text)`` of each."""
    seen: dict[str, int] = {}
    headings = []
    for k, tok in enumerate(tokens):
        if tok.type not in ("heading_open", "heading_close"):
            continue
        level = min(int(tok.tag[1]) + shift, 6)
        tok.tag = f"h{level}"
        if tok.type == "heading_close":
            continue
        text = strip_tags(md.renderer.renderInline(tokens[k + 1].children or [], md.options, env))
        base = id_prefix + slug(text)
        count = seen.get(base, 0)
        seen[base] = count + 1
        ident = base if count == 0 else f"{base}-{count + 1}"
        tok.attrSet("id", ident)
        headings.append((level, ident, text))
    return headings


def markdown_to_html(
    text: str, *, id_prefix: str = "md-", shift: int = 0, skip_title: bool = False
) -> tuple[str, list[tuple[int, str, str]]]:
    """Markdown (CommonMark and pipe tables) as HTML for the page. Raw HTML in the text is escaped;
    links keep their text (and the target in parentheses), except links to ``#anchor`` in the page.

    ``shift`` demotes headings (``#`` becomes ``h(1 + shift)``); ``id_prefix`` prefixes heading ids;
    ``skip_title`` drops a leading level-1 heading. Returns ``(html, headings)`` with ``headings`` a
    list of ``(level, id, text)`` of the headings written."""
    env: dict[str, Any] = {}
    tokens = _MD.parse(text, env)
    if skip_title and tokens and tokens[0].type == "heading_open" and tokens[0].tag == "h1":
        tokens = tokens[3:]
    headings = _name_headings(tokens, _MD, env, id_prefix, shift)
    return _MD.renderer.render(tokens, _MD.options, env), headings
