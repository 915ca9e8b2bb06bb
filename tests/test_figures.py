"""The report's figures: legible where they are shown, legends in words, a document's points told apart, the root
locus drawn as its convention has it (continuous branches, × poles, ○ zeros)."""

from __future__ import annotations

import math
import re
import struct

import numpy as np

from invpend_mj.analysis import roa
from invpend_mj.controllers import DESIGNS
from invpend_mj.controllers.root_locus import PD_SPEC, root_locus_figure, root_locus_pd, root_locus_pid
from invpend_mj.documents import doc002
from invpend_mj.io.plots import MAX_WIDTH_PX, design_charts, roa_figure, time_panels
from invpend_mj.linear import analytic

CODE_ID = re.compile(r"\b[a-z0-9]+_[a-z0-9_]+\b|" + "|".join(re.escape(name) for name in DESIGNS if "-" in name))
"""What a code identifier looks like (position_rate_limit, a law's name such as root-locus-pd); legends and
labels are in words."""


def _texts(fig) -> list[str]:
    out = []
    for ax in fig.axes:
        legend = ax.get_legend()
        out += [t.get_text() for t in legend.get_texts()] if legend else []
        out += [ax.get_xlabel(), ax.get_ylabel(), ax.get_title()] + [t.get_text() for t in ax.get_yticklabels()]
    return [t for t in out if t]


def _smallest_text_px(fig) -> float:
    """Return the smallest font of the figure's texts, in pixels of its PNG."""
    sizes = [t.get_fontsize() for ax in fig.axes for t in ax.get_xticklabels() + ax.get_yticklabels()]
    sizes += [t.get_fontsize() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    return min(sizes) * fig.dpi / 72


def _legible(fig) -> None:
    width = fig.get_figwidth() * fig.dpi
    assert width <= MAX_WIDTH_PX <= 1100
    # shown at most MAX_WIDTH_PX wide, at 800 px about 770: every text at least ~8 px tall on the screen
    assert _smallest_text_px(fig) * min(1.0, 770 / width) >= 8.0


def test_every_report_figure_fits_the_column_it_is_shown_in(report):
    for png in sorted((report / "figures").glob("*.png")):
        width = struct.unpack(">I", png.read_bytes()[16:20])[0]  # the PNG's IHDR
        assert width <= MAX_WIDTH_PX, png.name


def test_the_root_locus_is_continuous_with_cross_poles_and_circle_zeros():
    lin = analytic.state_space(doc002.PARAMS)
    fig = root_locus_figure(lin, [root_locus_pd(lin), root_locus_pid(lin)])
    _legible(fig)
    ax = fig.axes[0]
    loci = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-" and len(ln.get_xdata()) > 500]
    assert len(loci) == 2 + 3  # the PD's two branches and the PID's three, each one line
    for ln in loci:
        z = np.asarray(ln.get_xdata()) + 1j * np.asarray(ln.get_ydata())
        inside = (np.abs(z.real) < 25) & (np.abs(z.imag) < 15)
        assert np.abs(np.diff(z[inside])).max() < 0.1  # no jumps between branches within the frame
    # the open-loop poles +-sqrt(a) of eq (2.12) as crosses; the PD's zero -Kp/Kd as an open circle
    p = doc002.PARAMS
    a = (p.M + p.m) * p.g / (p.M * p.l)
    zeta, wn = PD_SPEC["zeta"], PD_SPEC["omega_n"]
    pd_zero = -(wn**2 + a) / (2 * zeta * wn)  # Kp = (wn^2 + a)/b, Kd = 2 zeta wn / b
    crosses = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
    circles = [ln for ln in ax.get_lines() if ln.get_marker() == "o"]
    assert any(np.allclose(sorted(ln.get_xdata()), [-math.sqrt(a), math.sqrt(a)]) for ln in crosses)
    assert all(ln.get_markerfacecolor() == "none" for ln in circles)
    assert any(np.isclose(ln.get_xdata(), pd_zero).any() for ln in circles)
    labels = _texts(fig)
    assert not [t for t in labels if CODE_ID.search(t)], labels


def test_a_documents_printed_points_each_have_their_own_marker_and_an_inset_shows_where_curves_overlap():
    t = np.linspace(0, 1, 200)
    y = np.sin(3 * t)
    fig = time_panels("title", [{"ylabel": "θ (rad)", "lines": [(t, y, "MuJoCo", "mujoco"), (t, y, "linear", "linear")],
                                 "marks": [(0.5, 1.0, "Table 1, nonlinear"), (0.5, 0.99, "Table 1, linear")],
                                 "inset": ((0.4, 0.6), (0.95, 1.01))}])
    _legible(fig)
    main = fig.axes[0]
    inset = main.child_axes[0]
    marks = [ln for ln in main.get_lines() if ln.get_label().startswith("Table 1")]
    assert len({ln.get_marker() for ln in marks}) == 2  # told apart, not two identical diamonds
    assert inset.get_xlim() == (0.4, 0.6) and len(inset.get_lines()) == 4  # both curves and both points, magnified


def test_the_design_charts_are_legible_and_the_roa_speaks_in_words():
    w = np.array([2.0, 10.0, 30.0])
    charts = {z: {xi: (w, w / 10, w / 5) for xi in (0.2, 0.6)} for z in (100, 10, 5, 1, 0.5, 0.1)}
    chosen = {"z": 5, "omega_n": 10.0, "xi": 0.6, "peak": 1.0, "settling": 2.0}
    for quantity in ("peak", "settling"):
        _legible(design_charts(charts, chosen, "Figure 6", quantity))
    report = {"model": "m", "controller": "c", "duration_s": 20.0, "resolution_deg": 0.01,
              "roa_deg": {case: 10.0 for case in roa.CASES}}
    fig = roa_figure(report, roa.CASE_LABELS)
    _legible(fig)
    ticks = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    assert ticks == [roa.CASE_LABELS[c] for c in roa.CASES]
    assert not [t for t in ticks if CODE_ID.search(t)]


def test_every_report_figure_has_a_white_background_for_a_dark_page(report):
    import imageio.v3 as iio

    for png in sorted((report / "figures").glob("*.png")):
        pixels = iio.imread(png)
        assert pixels.shape[2] in (3, 4) and (pixels[0, 0, :3] == 255).all(), png.name
        assert pixels.shape[2] == 3 or (pixels[..., 3] == 255).all(), png.name  # opaque
