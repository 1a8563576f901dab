"""The page as HTML: the jinja2 templates in ``templates/`` (the document, a numbered table, a
numbered figure; autoescaped, so the fragments the sections write are passed as
:class:`markupsafe.Markup`), the style sheet ``templates/page.css``, and :class:`Page`, which numbers
the figures and tables and collects the subsections and timings while the sections are written."""

from __future__ import annotations

import base64
import io
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from jinja2 import Environment, FileSystemLoader
from markupsafe import Markup

from armlab.report.format import esc, slug, strip_tags

__all__ = ["Page", "render_document", "timed"]

_TEMPLATES = Path(__file__).resolve().parent / "templates"
_ENV = Environment(
    loader=FileSystemLoader(_TEMPLATES),
    autoescape=True,
    trim_blocks=True,
    lstrip_blocks=True,
    keep_trailing_newline=True,
)


@dataclass
class Page:
    """What the builder accumulates: numbered figures and tables, subsections, timings (s).

    ``quick``: the quick build (fewer samples); ``dpi``: the resolution of the figures; ``svg``:
    figures embedded as SVG instead of PNG."""

    quick: bool
    dpi: int
    svg: bool = False
    figures: int = 0
    tables: int = 0
    subsections: dict[str, list[tuple[str, str]]] = field(default_factory=dict)
    timings: list[tuple[str, float]] = field(default_factory=list)
    current: str = ""

    def h3(self, title: str, ident: str | None = None) -> str:
        """A subsection heading of the current section, listed in the contents."""
        ident = ident or f"{self.current}-{slug(title)}"
        self.subsections.setdefault(self.current, []).append((ident, title))
        return f'<h3 id="{esc(ident)}">{esc(title)}</h3>\n'

    def figure(
        self, fig: Any, ident: str, caption: str, *, dpi: int | None = None, alt: str = ""
    ) -> str:
        """The next numbered figure: the matplotlib figure ``fig`` rendered once, as an embedded
        PNG (SVG when the page's ``svg`` is set), with the ``caption`` (HTML) and ``alt`` text (the
        caption's text when empty)."""
        self.figures += 1
        buf = io.BytesIO()
        fmt = "svg" if self.svg else "png"
        fig.savefig(buf, format=fmt, dpi=dpi or self.dpi, facecolor="white")
        return self._figure_html(buf.getvalue(), "image/svg+xml" if self.svg else "image/png",
                                 ident, caption, alt)  # fmt: skip

    def image(
        self, png: bytes, ident: str, caption: str, *, alt: str = "", width: int | None = None
    ) -> str:
        """The next numbered figure from a PNG file's bytes ``png`` (a raster figure of
        :mod:`armlab.viz.raster`), shown ``width`` px wide (its own width when None), with the
        ``caption`` (HTML) and ``alt`` text (the caption's text when empty)."""
        self.figures += 1
        return self._figure_html(png, "image/png", ident, caption, alt, width)

    def _figure_html(
        self, data: bytes, mime: str, ident: str, caption: str, alt: str, width: int | None = None
    ) -> str:
        return _ENV.get_template("figure.html.j2").render(
            ident=ident,
            mime=mime,
            png_base64=base64.b64encode(data).decode("ascii"),
            alt=alt or strip_tags(caption),
            number=self.figures,
            caption=Markup(caption),
            width=width,
        )

    def table(
        self,
        ident: str,
        caption: str,
        header: Sequence[str],
        rows: Sequence[str],
        *,
        cls: str = "",
        head_html: str | None = None,
    ) -> str:
        """The next numbered table. ``rows`` are ready ``<tr>...</tr>`` strings; ``header`` the
        header cells (HTML), or ``head_html`` the whole header (``""``: none)."""
        self.tables += 1
        return _ENV.get_template("table.html.j2").render(
            number=self.tables,
            caption=Markup(caption),
            ident=ident,
            cls=cls,
            header=[Markup(h) for h in header],
            head_html=None if head_html is None else Markup(head_html),
            rows=[Markup(r) for r in rows],
        )


def timed(page: Page, label: str, fn: Callable[[], Any]) -> Any:
    """``fn()``, its wall time (s) added to the page's timings under ``label``."""
    t0 = time.perf_counter()
    value = fn()
    page.timings.append((label, time.perf_counter() - t0))
    return value


#: The page's title and first line for the PRRR arm.
PRRR_HEADING = "Designing, modelling, control and simulation of a 4-joint PRRR manipulator, redone"
PRRR_LEDE = (
    "Kinematics, inverse kinematics, singularities, dynamics and PD control of the design report's "
    "arm, derived again and checked, with the report's errors corrected."
)


def render_document(
    *,
    title: str,
    version: str,
    robot_name: str,
    sections: Sequence[tuple[str, str, str]],
    subsections: dict[str, list[tuple[str, str]]],
    heading: str = PRRR_HEADING,
    lede: str = PRRR_LEDE,
) -> str:
    """The whole page: ``sections`` are ``(id, title, body HTML)`` in order, ``subsections`` the
    ``(id, title)`` of each section's subsections for the contents; ``heading`` and ``lede`` the
    page's title and its first line (text)."""
    return _ENV.get_template("page.html.j2").render(
        title=title,
        heading=heading,
        lede=lede,
        version=version,
        robot_name=robot_name,
        css=Markup((_TEMPLATES / "page.css").read_text(encoding="utf-8")),
        sections=[
            {"id": i, "title": t, "body": Markup(b), "subsections": subsections.get(i, [])}
            for i, t, b in sections
        ],
    )
