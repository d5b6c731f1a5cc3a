"""The claim registry, the report's rendering of it, and the claims added to it.

The new claims are checked against closed forms that do not use the engine: the
torsional moment of a uniform arc bent out of the vertical plane, the tip of two
planar arcs, the routed length of a tendon over constant-curvature segments.
"""

from __future__ import annotations

import html
import math

import numpy as np
import pytest

from tailload.paper.claims import (
    CLAIMS,
    ROUND_OFF,
    Claim,
    check_claims,
    claim,
    required_displacement,
    tip_path,
)
from tailload.paper.report import NOTES, inline_html, render_html, render_markdown
from tailload.paper.studies import STUDY_NAMES, load_study, run_study

#: Claims that hold by how the model or the study is set up (identities, symmetries).
BY_CONSTRUCTION = {
    "fig7-in-plane",
    "fig8-gravity-duration",
    "fig8-inertia-speed",
    "fig8-sum",
    "fig8-mean-inertia",
    "fig9-time-invariant",
    "concl-a-straight-largest",
    "fig10-fz",
    "fig10-mz-supplementary",
    "fig10-mz-odd",
    "fig12a-range-constant",
    "fig12a-linear",
}


@pytest.fixture(scope="module")
def runs():
    return {name: run_study(load_study(name)) for name in STUDY_NAMES}


@pytest.fixture(scope="module")
def claims(runs):
    return {c.id: c for c in check_claims(runs)}


# -- the registry -----------------------------------------------------------------------------
def test_every_registered_claim_is_complete(claims):
    assert list(claims) == list(CLAIMS)  # one measured claim per entry, in registry order
    for spec in CLAIMS.values():
        for text in (spec.id, spec.figure, spec.statement, spec.criterion):
            assert isinstance(text, str) and text.strip(), spec.id
    for c in claims.values():
        assert isinstance(c, Claim)
        assert c.measured.strip() and c.values, c.id
        assert all(isinstance(v, float) and math.isfinite(v) for v in c.values.values()), c.id
        assert c.figure == CLAIMS[c.id].figure and c.criterion == CLAIMS[c.id].criterion


def test_ids_are_unique_and_registering_twice_is_refused():
    ids = [spec.id for spec in CLAIMS.values()]
    assert len(ids) == len(set(ids)) == len(CLAIMS)
    before = dict(CLAIMS)
    with pytest.raises(ValueError, match="^claim id: 'fig10-fz' is registered twice"):
        claim(id="fig10-fz", figure="10", statement="again", criterion="none")
    with pytest.raises(ValueError, match="^claim criterion: must not be empty"):
        claim(id="a-new-id", figure="10", statement="text", criterion=" ")
    assert CLAIMS == before


def test_true_by_construction_claims_are_marked(claims):
    marked = {c.id for c in claims.values() if c.by_construction}
    assert marked == BY_CONSTRUCTION
    for c in claims.values():
        assert c.by_construction == bool(c.construction.strip())


def test_the_report_renders_every_claim_once(claims):
    items = list(claims.values())
    md = render_markdown([], items, {"note": "see `tailload run`"})
    page = render_html([], items, {"note": "see `tailload run`"}, lambda stem: b"")
    for c in items:
        assert md.count(c.statement.replace("|", "\\|")) == 1, c.id
        assert page.count(inline_html(c.statement)) == 1, c.id
        assert md.count(f"`{c.id}`") == 1 and page.count(f"<code>{c.id}</code>") == 1
        row = next(line for line in md.splitlines() if f"`{c.id}`" in line)
        assert ("by construction: " in row) == c.by_construction
        assert row.endswith("| holds |" if c.holds else "| **does not hold** |")
    built = sum(c.by_construction for c in items)
    assert f"({built} of them by construction, {len(items) - built} findings)" in md
    assert page.count('<span class="built">by construction</span>') == built
    assert "<code>tailload run</code>" in page and "`" not in page
    for note in NOTES:
        assert note in md


def test_inline_html_renders_code_and_escapes():
    assert inline_html("run `tailload run` <now> & **then** *this*") == (
        "run <code>tailload run</code> &lt;now&gt; &amp; <b>then</b> <em>this</em>"
    )
    assert inline_html("a * b * c") == html.escape("a * b * c")


# -- the new claims ---------------------------------------------------------------------------
def _theta_minus_sin_over_square(theta: np.ndarray) -> np.ndarray:
    """(theta - sin theta) / theta^2, by its Taylor series below 0.5 (no cancellation)."""
    small = theta < 0.5
    t = np.where(small, theta, 0.0)
    series = sum(
        (-1) ** k * t ** (2 * k + 1) / math.factorial(2 * k + 3) for k in range(8)
    )  # theta/3! - theta^3/5! + ...
    big = np.where(small, 1.0, theta)
    return np.where(small, series, (big - np.sin(big)) / big**2)


def test_fig10_mz_matches_the_closed_form_of_an_arc_out_of_plane(runs, claims):
    """m_z = M g y_c, y_c = sin(phi) L (theta - sin theta) / theta^2 for a uniform arc."""
    c = claims["fig10-mz-out-of-plane"]
    assert c.holds and not c.by_construction
    for r in runs["bending-plane"].runs:
        tail, phi = r.study.case.tail, r.study.value
        theta = np.hypot(r.curvature[:, 0, 0], r.curvature[:, 0, 1]) * tail.length
        y_c = tail.length * _theta_minus_sin_over_square(theta)
        exact = tail.mass * tail.gravity * math.sin(phi) * y_c
        np.testing.assert_allclose(r.total.moment[:, 2], exact, rtol=0, atol=1e-12)
        peak = tail.mass * tail.gravity * math.sin(phi) * 0.5 * (2 / math.pi) * (1 - 2 / math.pi)
        assert c.values[f"peak_mz_{r.name}_Nm"] == pytest.approx(abs(peak), abs=1e-12)
    assert c.values["min_mz_inside_Nm"] > 0.0
    assert c.values["max_abs_mz_in_plane_Nm"] < ROUND_OFF


def test_conclusion_a_straight_tail_gives_the_largest_gravity_moment(runs, claims):
    c = claims["concl-a-straight-largest"]
    assert c.holds and c.by_construction
    assert c.values["max_ratio_gravity"] <= 1.0 + 1e-12
    # inertia can exceed it: the 3 s case pulls |m_y| beyond the straight value at the start
    fast = runs["speed"].runs[0]
    assert np.max(np.abs(fast.total.moment[:, 1])) > abs(fast.total.moment[0, 1])
    assert c.values["max_ratio_total"] > 1.0


def _two_arc_tip(l1: float, l2: float, theta1: float, theta2: float) -> np.ndarray:
    """Tip (z, x) of two planar arcs bent toward +x, the second tangent to the first."""
    r1, r2 = l1 / theta1, l2 / theta2
    joint = np.array([r1 * math.sin(theta1), r1 * (1 - math.cos(theta1))])
    step = r2 * np.array(
        [math.sin(theta1 + theta2) - math.sin(theta1), math.cos(theta1) - math.cos(theta1 + theta2)]
    )
    return joint + step


def test_conclusion_b_tip_range_matches_two_arcs(runs, claims):
    c = claims["concl-b-tip-range"]
    assert c.holds
    for r in runs["segment-length"].runs:
        l1 = r.study.value
        tip = _two_arc_tip(l1, 0.5 - l1, math.pi / 4, math.pi / 2)
        reach = float(np.hypot(tip[0] - 0.5, tip[1]))  # from the straight tip (z, x) = (0.5, 0)
        assert c.values[f"tip_range_m_{r.name}"] == pytest.approx(reach, rel=1e-9)
        path = tip_path(r)
        np.testing.assert_allclose(path[r.time.size // 2, [2, 0]], tip, atol=1e-12)


def test_conclusion_b_actuation_does_not_hold_and_says_why(runs, claims):
    """Geometric displacement r (theta_1 + theta_2) |cos psi| of the cable at psi = pi."""
    c = claims["concl-b-actuation"]
    assert not c.holds and not c.by_construction
    geometric = 0.008 * (math.pi / 4 + math.pi / 2)
    seglen = runs["segment-length"].runs
    for r in seglen:
        assert c.values[f"geometric_displacement_m_{r.name}"] == pytest.approx(geometric, rel=1e-12)
    d = [c.values[f"displacement_m_{r.name}"] for r in seglen]
    assert all(a > b for a, b in zip(d, d[1:], strict=False))  # a shorter L1 needs more, not less
    assert "A shorter L1 does not need less." in c.measured
    direct = required_displacement(seglen[0])
    assert direct["displacement_m"] == c.values[f"displacement_m_{seglen[0].name}"]


def test_fig7_claims_measure_the_whole_profile(runs, claims):
    shapes, seg1 = claims["fig7-similar-shapes"], claims["fig7-segment1-dominates"]
    assert shapes.holds and seg1.holds
    modes = runs["modes"].runs
    s1 = modes[0].total.moment[:, 1] - modes[0].total.moment[0, 1]
    for r in modes[1:]:
        m = r.total.moment[:, 1] - r.total.moment[0, 1]
        a, b = s1 - s1.mean(), m - m.mean()
        pearson = float(a @ b / math.sqrt((a @ a) * (b @ b)))
        assert shapes.values[f"correlation_my_{r.name}"] == pytest.approx(pearson, rel=1e-12)
        for key in ("fx", "fz", "my"):
            assert -1.0 <= seg1.values[f"correlation_{key}_{r.name}"] <= 1.0
            assert seg1.values[f"perturbation_{key}_{r.name}"] > 0.0
    assert shapes.values["min_correlation"] == min(
        v for k, v in shapes.values.items() if k.startswith("correlation_")
    )


def test_fig9_magnitude_is_the_minimum_over_the_profile(runs, claims):
    c = claims["fig9-magnitude"]
    for r in runs["bending-angle"].runs:
        at_peak = abs(float(r.gravity.moment[int(np.argmin(np.abs(r.time - r.peak_time))), 1]))
        assert c.values[f"my_at_peak_{r.name}_Nm"] == at_peak
