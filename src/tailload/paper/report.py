"""The reproduction report (Markdown, HTML): every claim once, beside the figures.

:func:`render_markdown` and :func:`render_html` lay out the measured claims
(:mod:`tailload.paper.claims`, one table listing each claim once with its figure,
statement, measurement, criterion, basis and verdict), tailload's own closed-loop
checks (their own table and count), the readings the reproduction makes of the
paper (:data:`NOTES`) and every figure with its caption, data files and links to the
claims about it. The HTML page is self-contained (PNGs embedded as base64);
```code``` spans and ``**bold**`` of the texts are rendered as HTML, never shown raw.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from tailload.paper.claims import Claim

__all__ = [
    "FigureEntry",
    "NOTES",
    "inline_html",
    "render_markdown",
    "render_html",
]


@dataclass(frozen=True, slots=True, kw_only=True)
class FigureEntry:
    """A figure of the reproduction, as listed in the report.

    Attributes
    ----------
    stem : str
        File stem (``fig07_mode_loading``); the files are ``stem.<format>``.
    paper : str
        The paper's figure it redraws (``"Fig. 7"``), or ``"extra"``.
    title : str
        One-line title.
    caption : str
        What the figure shows and what it supports.
    csv : tuple of str
        The data files of the figure.
    note : str
        An optional paragraph shown after the caption (e.g. the paper's own words).
    formats : tuple of str
        The image formats written (``png`` first).
    """

    stem: str
    paper: str
    title: str
    caption: str
    csv: tuple[str, ...] = ()
    note: str = ""
    formats: tuple[str, ...] = ("png",)


#: The readings the reproduction makes of the paper, and its choices.
NOTES: tuple[str, ...] = (
    "Every claim is measured over the whole profile of every case it concerns (all 501 samples "
    "of the motion), never at one instant; criteria marked 'ours' are the reproduction's, where the "
    "paper states a trend without a measure.",
    "Claims marked *by construction* hold because of how the model or the study is set up (an "
    "identity of the equations or a symmetry of the case files); they check the engine, not a "
    "finding of the paper. The others are findings the numbers could have contradicted.",
    "Durations of 3-7 s (Fig. 8): read as the total duration of the motion, two equal spans out "
    "and back (1.5 s + 1.5 s ... 3.5 s + 3.5 s); the text ('time spans of 3, 4, 5, 6 and 7 "
    "seconds') could also mean each span. The gravitational claims do not depend on the reading; "
    "the inertial peaks scale as 1/T^2 either way.",
    "'Sixth-order polynomials' (p. 4): read as the rest-to-rest quintic, the polynomial with six "
    "coefficients (degree 5) that sets the curvature, its rate and its acceleration at both ends "
    "of a span (rates and accelerations zero); a degree-6 polynomial would need a seventh "
    "condition the paper does not give.",
    "Segment-length study (Figs. 11b, 12b, conclusion (b)): the paper fixes the total mass (2.25 kg) "
    "but not how it is split; the reproduction keeps the density uniform, so each segment's mass "
    "is proportional to its length (m1 = 2.25 kg L1 / 0.5 m). The case files say so.",
    "Gravity-only figures (9, 12, 13) show the gravitational part (paper Eq. 4) of the full "
    "computation; the engine always computes gravity, inertia and their sum.",
    "Conclusion (b)'s actuation: the paper gives no core or actuator layout; the required "
    "actuation uses the design of the closed loop (rods on segment 1, cables on segment 2 at "
    "8 mm, a 2 mm steel core of 200 GPa).",
    "The quarter-circle moment drop is 1 - 8/pi^2 = 0.18943 (centre of mass from L/2 to 4L/pi^2 "
    "along z), the paper's 18.94 %; it is sometimes written '1 - 4/pi^2' (59.47 %), a slip "
    "for it.",
    "The paper's text refers to 'Figure 14(b)' for the two-segment mass study; it means Fig. 13(b).",
    "Mass split study (Fig. 13b): density blended linearly over +-0.01 m around the joint (paper).",
)


# -- helpers -------------------------------------------------------------------------------
def _figure_keys(entry: FigureEntry) -> set[str]:
    return set(re.findall(r"\d+[ab]?", entry.paper))


def _figure_claims(entry: FigureEntry, claims: Sequence[Claim]) -> list[Claim]:
    keys = _figure_keys(entry)
    return [c for c in claims if c.figure in keys or c.figure.rstrip("ab") in keys]


def _figure_checks(entry: FigureEntry, checks: Sequence[Claim]) -> list[Claim]:
    return [c for c in checks if c.figure == entry.stem]


def _summary_line(claims: Sequence[Claim], checks: Sequence[Claim]) -> str:
    held = sum(c.holds for c in claims)
    built = sum(c.by_construction for c in claims)
    line = (
        f"{held} of {len(claims)} claims hold ({built} of them by construction, "
        f"{len(claims) - built} findings)."
    )
    failed = [c.id for c in claims if not c.holds]
    if failed:
        line += f" Does not hold: {', '.join(failed)}."
    if checks:
        line += (
            f" Closing the loop (tailload's own check, not a claim of the paper): "
            f"{sum(c.holds for c in checks)} of {len(checks)} hold."
        )
    return line


def _basis(c: Claim) -> str:
    return f"by construction: {c.construction}" if c.by_construction else "finding"


def _vector_formats(entry: FigureEntry) -> list[str]:
    return [f for f in entry.formats if f != "png"]


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


# -- Markdown ------------------------------------------------------------------------------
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
        The measured claims of the paper; each is listed once, in the claims table.
    meta : mapping of str to str
        Header facts (version, run time, samples...), shown as a list.
    checks : sequence of Claim, optional
        tailload's own checks (closing the loop): their own table and count; the figure
        whose stem is their ``figure`` links to them.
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
        "| id | figure | claim (paper) | measured | criterion | basis | verdict |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        mark = "holds" if c.holds else "**does not hold**"
        lines.append(
            f'| <a id="claim-{c.id}"></a>`{c.id}` | {c.figure} | {_md_cell(c.statement)} | '
            f"{_md_cell(c.measured)} | {_md_cell(c.criterion)} | {_md_cell(_basis(c))} | {mark} |"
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
                f'| <a id="claim-{c.id}"></a>`{c.id}` | {_md_cell(c.statement)} | '
                f"{_md_cell(c.measured)} | {_md_cell(c.criterion)} | {mark} |"
            )
    lines += ["", "## Notes: readings of the paper and choices", ""]
    lines += [f"- {n}" for n in NOTES]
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
        files = [f"[`{f}`]({f})" for f in entry.csv]
        vector = [f"[`{entry.stem}.{x}`]({entry.stem}.{x})" for x in _vector_formats(entry)]
        if files:
            lines.append(
                "Data: " + ", ".join(files) + (f"; vector: {', '.join(vector)}" if vector else "")
            )
            lines.append("")
        about = [*_figure_claims(entry, claims), *_figure_checks(entry, checks)]
        if about:
            lines.append(
                "Claims: " + ", ".join(f"[`{c.id}`](#claim-{c.id}) ({c.verdict})" for c in about)
            )
    return "\n".join(lines).rstrip() + "\n"


# -- HTML ----------------------------------------------------------------------------------
_CODE = re.compile(r"`([^`]+)`")
_BOLD = re.compile(r"\*\*([^*]+)\*\*")
_EMPH = re.compile(r"(?<![\w*])\*([^*\s][^*]*)\*(?![\w*])")


def inline_html(text: str) -> str:
    """Escape ``text`` for HTML and render its Markdown inline marks.

    ```code``` becomes ``<code>code</code>``, ``**bold**`` ``<b>bold</b>`` and
    ``*emphasis*`` ``<em>emphasis</em>``; nothing else is interpreted.
    """
    out = html.escape(text, quote=False)
    out = _CODE.sub(r"<code>\1</code>", out)
    out = _BOLD.sub(r"<b>\1</b>", out)
    return _EMPH.sub(r"<em>\1</em>", out)


_CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{font-size:1.25em;margin-top:2em;border-bottom:1px solid #ddd;padding-bottom:.2em}
table{border-collapse:collapse;width:100%;font-size:.85em}td,th{border:1px solid #ddd;padding:.35em .5em;
vertical-align:top;text-align:left}th{background:#f4f4f4}code{font-size:.92em}
.holds{color:#1a7f37;font-weight:600;white-space:nowrap}.fails{color:#cf222e;font-weight:600;white-space:nowrap}
.built{color:#555;font-style:italic}
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}figcaption{font-size:.92em;color:#444}
.summary{font-size:1.1em}
"""


def _verdict_html(c: Claim) -> str:
    cls = "holds" if c.holds else "fails"
    return f'<span class="{cls}">{html.escape(c.verdict)}</span>'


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
    h = inline_html
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>tailload: reproduction of Rone &amp; Ben-Tzvi, IDETC 2014</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>tailload: reproduction of Rone &amp; Ben-Tzvi, IDETC 2014 (DETC2014-34678)</h1>",
        f'<p class="summary"><b>{h(_summary_line(claims, checks))}</b></p><ul>',
    ]
    out += [f"<li>{h(k)}: {h(v)}</li>" for k, v in meta.items()]
    out += [
        "</ul>",
        "<h2>Claims</h2>",
        "<table><tr><th>id</th><th>figure</th><th>claim (paper)</th><th>measured</th>"
        "<th>criterion</th><th>basis</th><th>verdict</th></tr>",
    ]
    for c in claims:
        basis = (
            f'<span class="built">by construction</span>: {h(c.construction)}'
            if c.by_construction
            else "finding"
        )
        out.append(
            f'<tr id="claim-{e(c.id)}"><td><code>{e(c.id)}</code></td><td>{e(c.figure)}</td>'
            f"<td>{h(c.statement)}</td><td>{h(c.measured)}</td><td>{h(c.criterion)}</td>"
            f"<td>{basis}</td><td>{_verdict_html(c)}</td></tr>"
        )
    out.append("</table>")
    if checks:
        out += [
            "<h2>Closing the loop (forward model)</h2>",
            "<table><tr><th>id</th><th>check (tailload)</th>"
            "<th>measured</th><th>criterion</th><th>verdict</th></tr>",
        ]
        for c in checks:
            out.append(
                f'<tr id="claim-{e(c.id)}"><td><code>{e(c.id)}</code></td><td>{h(c.statement)}</td>'
                f"<td>{h(c.measured)}</td><td>{h(c.criterion)}</td><td>{_verdict_html(c)}</td></tr>"
            )
        out.append("</table>")
    out += ["<h2>Notes: readings of the paper and choices</h2><ul>"]
    out += [f"<li>{h(n)}</li>" for n in NOTES]
    out.append("</ul>")
    for entry in figures:
        data = base64.b64encode(images(entry.stem)).decode("ascii")
        out += [
            f"<h2>{e(entry.paper)}: {e(entry.title)}</h2>",
            f'<figure><img alt="{e(entry.title)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{h(entry.caption)}</figcaption></figure>",
        ]
        if entry.note:
            out.append(f"<p>{h(entry.note)}</p>")
        if entry.csv:
            vector = [
                f'<a href="{e(entry.stem)}.{x}"><code>{e(entry.stem)}.{x}</code></a>'
                for x in _vector_formats(entry)
            ]
            out.append(
                "<p>Data: "
                + ", ".join(f'<a href="{e(f)}"><code>{e(f)}</code></a>' for f in entry.csv)
                + (f"; vector: {', '.join(vector)}" if vector else "")
                + "</p>"
            )
        about = [*_figure_claims(entry, claims), *_figure_checks(entry, checks)]
        if about:
            out.append(
                "<p>Claims: "
                + ", ".join(
                    f'<a href="#claim-{e(c.id)}">{e(c.id)}</a> ({_verdict_html(c)})' for c in about
                )
                + "</p>"
            )
    out.append("</body></html>")
    return "\n".join(out) + "\n"
