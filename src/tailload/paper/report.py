"""The paper's claims, checked in numbers, and the reproduction report (Markdown, HTML).

:func:`check_claims` measures every claim the paper (and its closed forms) makes about
its studies on computed study runs (:mod:`tailload.paper.studies`), with a few extra
engine runs where a claim needs them (an independent gravity/inertia split, exact
span averages, mirrored bending planes). Each :class:`Claim` carries the measured
value, the criterion and whether it holds. :func:`render_markdown` and
:func:`render_html` lay the claims out beside the figures; the HTML page is
self-contained (PNGs embedded as base64).

:func:`check_closed_loop` measures tailload's own closed-loop check (not a claim of
the paper): the forward Cosserat model driven open loop by the required actuation of
a paper mode follows the prescribed motion and its base loading. Those checks are
kept apart from the paper's claims (their own table and count in the report).

Tolerances: an identity that holds exactly in the model ("identical", "= 0") is
judged against ``ROUND_OFF`` (1e-9 N or N m, about 1e-10 of the loads involved);
the engine's quadrature is at round-off level (``tailload.model.loading``).
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from tailload.paper.claims import Claim

if TYPE_CHECKING:
    pass

__all__ = [
    "FigureEntry",
    "render_markdown",
    "render_html",
]

Array = NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class FigureEntry:
    """A figure of the reproduction, as listed in the report.

    Attributes
    ----------
    stem : str
        File stem (``fig07_mode_loading``); the files are ``stem.png`` and ``stem.svg``.
    paper : str
        The paper's figure it redraws (``"Fig. 7"``), or ``"extra"``.
    title : str
        One-line title.
    caption : str
        What the figure shows.
    csv : tuple of str
        The data files of the figure.
    note : str
        An optional paragraph shown after the caption (e.g. the paper's own words).
    """

    stem: str
    paper: str
    title: str
    caption: str
    csv: tuple[str, ...] = ()
    note: str = ""


# -- rendering -----------------------------------------------------------------------------
_NOTES = (
    "Gravity-only figures (9, 12, 13) show the gravitational part (paper Eq. 4) of the full "
    "computation; the engine always computes gravity, inertia and their sum.",
    "Segment-length study (Figs. 11b, 12b): the paper fixes the total mass (2.25 kg) but not how "
    "it is split; we keep the density UNIFORM, so each segment's mass is proportional to its "
    "length (m1 = 2.25 kg L1 / 0.5 m). The case files say so.",
    "The quarter-circle moment drop is not '1 - 4/pi^2' (59.47 %); the closed form is "
    "1 - 8/pi^2 = 0.18943 (centre of mass from L/2 to 4L/pi^2 along z), which is the paper's "
    "18.94 %.",
    "The paper's text refers to 'Figure 14(b)' for the two-segment mass study; it means Fig. 13(b).",
    "Mass split study (Fig. 13b): density blended linearly over +-0.01 m around the joint (paper).",
)


def _claims_by_figure(claims: Sequence[Claim]) -> dict[str, list[Claim]]:
    out: dict[str, list[Claim]] = {}
    for c in claims:
        out.setdefault(c.figure, []).append(c)
    return out


def _figure_claims(entry: FigureEntry, claims: Sequence[Claim]) -> list[Claim]:
    keys = set(re.findall(r"\d+[ab]?", entry.paper))
    return [c for c in claims if c.figure in keys or c.figure.rstrip("ab") in keys]


def _figure_checks(entry: FigureEntry, checks: Sequence[Claim]) -> list[Claim]:
    return [c for c in checks if c.figure == entry.stem]


def _summary_line(claims: Sequence[Claim], checks: Sequence[Claim]) -> str:
    held = sum(c.holds for c in claims)
    line = f"{held} of {len(claims)} claims hold."
    if checks:
        line += (
            f" Closing the loop (tailload's own check, not a claim of the paper): "
            f"{sum(c.holds for c in checks)} of {len(checks)} hold."
        )
    return line


def render_markdown(
    figures: Sequence[FigureEntry],
    claims: Sequence[Claim],
    meta: Mapping[str, str],
    checks: Sequence[Claim] = (),
) -> str:
    """The report as Markdown (images referenced by relative path).

    Parameters
    ----------
    figures : sequence of FigureEntry
        The figures, in order.
    claims : sequence of Claim
        The measured claims of the paper.
    meta : mapping of str to str
        Header facts (version, run time, samples...), shown as a list.
    checks : sequence of Claim, optional
        tailload's own checks (closing the loop, :func:`check_closed_loop`): their own
        table and count, and listed under the figure whose stem is their ``figure``.
    """
    lines = [
        "# tailload: reproduction of Rone & Ben-Tzvi, IDETC 2014 (DETC2014-34678)",
        "",
        f"**{_summary_line(claims, checks)}**",
        "",
    ]
    lines += [f"- {k}: {v}" for k, v in meta.items()]
    lines += [
        "",
        "## Claims",
        "",
        "| id | figure | claim (paper) | measured | verdict |",
        "|---|---|---|---|---|",
    ]
    for c in claims:
        mark = "holds" if c.holds else "**does not hold**"
        lines.append(
            f"| `{c.id}` | {c.figure} | {_md_cell(c.statement)} | {_md_cell(c.measured)} | {mark} |"
        )
    if checks:
        lines += [
            "",
            "## Closing the loop (forward model)",
            "",
            "| id | check (tailload) | measured | criterion | verdict |",
            "|---|---|---|---|---|",
        ]
        for c in checks:
            mark = "holds" if c.holds else "**does not hold**"
            lines.append(
                f"| `{c.id}` | {_md_cell(c.statement)} | {_md_cell(c.measured)} | "
                f"{_md_cell(c.criterion)} | {mark} |"
            )
    lines += ["", "## Notes and choices", ""]
    lines += [f"- {n}" for n in _NOTES]
    for entry in figures:
        lines += [
            "",
            f"## {entry.paper}: {entry.title}",
            "",
            f"![{entry.title}]({entry.stem}.png)",
            "",
            entry.caption,
            "",
        ]
        if entry.note:
            lines += [entry.note, ""]
        if entry.csv:
            lines.append(
                "Data: "
                + ", ".join(f"[`{f}`]({f})" for f in entry.csv)
                + f"; vector image: [`{entry.stem}.svg`]({entry.stem}.svg)"
            )
            lines.append("")
        for c in [*_figure_claims(entry, claims), *_figure_checks(entry, checks)]:
            lines.append(f"- **{c.verdict}** (`{c.id}`): {c.statement}  ")
            lines.append(f"  Measured: {c.measured}. Criterion: {c.criterion}.")
    return "\n".join(lines).rstrip() + "\n"


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:2em;border-bottom:1px solid #ddd;padding-bottom:.2em}
table{border-collapse:collapse;width:100%;font-size:.88em}td,th{border:1px solid #ddd;padding:.35em .5em;
vertical-align:top;text-align:left}th{background:#f4f4f4}code{font-size:.92em}
.holds{color:#1a7f37;font-weight:600;white-space:nowrap}.fails{color:#cf222e;font-weight:600;white-space:nowrap}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}figcaption{font-size:.92em;color:#444}
.summary{font-size:1.1em}ul.claims li{margin-bottom:.5em}
"""


def render_html(
    figures: Sequence[FigureEntry],
    claims: Sequence[Claim],
    meta: Mapping[str, str],
    images: Callable[[str], bytes],
    checks: Sequence[Claim] = (),
) -> str:
    """The report as one self-contained HTML page (PNG figures embedded as base64).

    Parameters
    ----------
    figures, claims, meta, checks
        As for :func:`render_markdown`.
    images : callable
        ``images(stem) -> bytes``: the PNG of a figure.
    """
    e = html.escape
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>tailload: reproduction of Rone &amp; Ben-Tzvi, IDETC 2014</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>tailload: reproduction of Rone &amp; Ben-Tzvi, IDETC 2014 (DETC2014-34678)</h1>",
        f'<p class="summary"><b>{e(_summary_line(claims, checks))}</b></p><ul>',
    ]
    out += [f"<li>{e(k)}: {e(v)}</li>" for k, v in meta.items()]
    out += [
        "</ul>",
        "<h2>Claims</h2>",
        "<table><tr><th>id</th><th>figure</th><th>claim (paper)</th>"
        "<th>measured</th><th>verdict</th></tr>",
    ]
    for c in claims:
        cls = "holds" if c.holds else "fails"
        out.append(
            f"<tr><td><code>{e(c.id)}</code></td><td>{e(c.figure)}</td><td>{e(c.statement)}</td>"
            f'<td>{e(c.measured)}</td><td class="{cls}">{e(c.verdict)}</td></tr>'
        )
    out.append("</table>")
    if checks:
        out += [
            "<h2>Closing the loop (forward model)</h2>",
            "<table><tr><th>id</th><th>check (tailload)</th>"
            "<th>measured</th><th>criterion</th><th>verdict</th></tr>",
        ]
        for c in checks:
            cls = "holds" if c.holds else "fails"
            out.append(
                f"<tr><td><code>{e(c.id)}</code></td><td>{e(c.statement)}</td><td>{e(c.measured)}</td>"
                f'<td>{e(c.criterion)}</td><td class="{cls}">{e(c.verdict)}</td></tr>'
            )
        out.append("</table>")
    out += ["<h2>Notes and choices</h2><ul>"]
    out += [f"<li>{e(n)}</li>" for n in _NOTES]
    out.append("</ul>")
    for entry in figures:
        data = base64.b64encode(images(entry.stem)).decode("ascii")
        out += [
            f"<h2>{e(entry.paper)}: {e(entry.title)}</h2>",
            f'<figure><img alt="{e(entry.title)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{e(entry.caption)}</figcaption></figure>",
        ]
        if entry.note:
            out.append(f"<p>{e(entry.note)}</p>")
        if entry.csv:
            out.append(
                "<p>Data: "
                + ", ".join(f'<a href="{e(f)}"><code>{e(f)}</code></a>' for f in entry.csv)
                + f'; vector image: <a href="{e(entry.stem)}.svg"><code>{e(entry.stem)}.svg</code></a></p>'
            )
        items = [*_figure_claims(entry, claims), *_figure_checks(entry, checks)]
        if items:
            out.append('<ul class="claims">')
            for c in items:
                cls = "holds" if c.holds else "fails"
                out.append(
                    f'<li><span class="{cls}">{e(c.verdict)}</span> (<code>{e(c.id)}</code>): '
                    f"{e(c.statement)}<br>Measured: {e(c.measured)}. Criterion: {e(c.criterion)}.</li>"
                )
            out.append("</ul>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
