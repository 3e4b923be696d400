"""Report section: source contributions at the compared model point, before/after the optimisation
(``toolkit.contributions``); only when the report knows a model."""

from __future__ import annotations

import numpy as np
from reportlab.lib.units import mm
from reportlab.platypus import CondPageBreak, KeepTogether, Paragraph

from reports.figures import _figure, report_style
from reports.pdf import ReportDocument, markup, table

TITLE = "Source contributions (road and internal sources, per 1/3-octave band)"
HATCHES = ("", "////", "\\\\\\\\", "xxxx", "....", "oo", "++")
GREYS = ("0.25", "white", "0.6", "white", "0.85", "white", "0.45")


def _point(model, dof):
    """The compared quantity as a model point: BODY:LONG:LAT, or the heave DOF of a body at (0, 0)."""
    from toolkit.model import parse_point

    if isinstance(dof, str) and ":" in dof:
        return parse_point(dof, "dof")
    for b in model.bodies:
        if b.heave == dof:
            return (b.name, 0.0, 0.0)
    return None


def contributions_numbers(inp, dof):
    """(before, after or None, change table or None, point, road) or None when no model/point is known."""
    from toolkit.contributions import design_change, source_contributions
    from toolkit.excitation import RoadExcitation

    model = inp.simulation.model if inp.simulation is not None else inp.expected_model
    if model is None and inp.optimization is not None:
        model = inp.optimization.model
    if model is None:
        return None
    point = _point(model, dof)
    if point is None:
        return None
    exc = inp.simulation.excitation if inp.simulation is not None else None
    road = exc if isinstance(exc, RoadExcitation) and exc.method == "filtered_white_noise" else RoadExcitation()
    fs = inp.recording.fs
    if inp.optimization is not None and inp.optimization.best:
        before, after, change = design_change(model, model.with_params(inp.optimization.best), point, road, fs=fs)
    else:
        before, after, change = source_contributions(model, point, road, fs=fs), None, None
    return before, after, change, point, road


def contributions_figure(results):
    """Stacked bars (grey fills and hatches, so a grey print reads) of each source's mean square per band."""
    with report_style():
        fig = _figure(1.4 + 2.0 * len(results))
        axes = fig.subplots(len(results), 1, sharex=True, squeeze=False)[:, 0]
        for ax, (name, res) in zip(axes, results.items(), strict=True):
            bands = res.bands
            x = np.arange(bands.shape[1])
            bottom = np.zeros(bands.shape[1])
            for k, s in enumerate(bands.index):
                y = np.maximum(bands.loc[s].to_numpy(), 0.0)
                ax.bar(x, y, bottom=bottom, label=s, facecolor=GREYS[k % len(GREYS)], edgecolor="black",
                       hatch=HATCHES[k % len(HATCHES)], linewidth=0.3)  # fmt: skip
                bottom += y
            ax.set_ylim(0, max(float(bottom.max()), 1e-30) * 1.25)  # room for the legend above the bars
            ax.set_ylabel("mean square ((m/s²)²)")
            ax.set_title(f"{name}: total RMS {res.total_rms_m_s2:.4g} m/s²")
            ax.legend(loc="upper left", ncols=len(bands.index))
        axes[-1].set_xticks(x, list(bands.columns), rotation=90)
        axes[-1].set_xlabel("1/3-octave band, nominal centre (Hz)")
        fig.suptitle("Source contributions per band")
    return fig


def contributions_section(doc: ReportDocument, inp, st, numbers, *, number: int) -> None:
    from reports.sections import fmt

    before, after, change, point, road = numbers
    doc.add(CondPageBreak(120 * mm), Paragraph(f"{number}. {TITLE}", st["h1"]))
    doc.add(Paragraph(markup(
        f"Mean square of the vertical acceleration at {before.point} of the model from the ISO 8608 road "
        f"(class {road.road_class}, G_q(n0) = {road.gq_n0:.3g} m³, {road.speed_m_s:g} m/s, tracks {road.tracks}) and from "
        f"each internal source, exact in the frequency domain at fs = {before.fs:g} Hz (toolkit.contributions: the "
        "sampled road PSD integrated per band, the sources' lines as phasors; the parts add up to the stationary "
        "Lyapunov mean square)." + (" Before and after the optimisation's parameters." if after is not None else "")),
        st["body"]))  # fmt: skip
    ms = before.mean_square_m2_s4
    rows = [[s, fmt(before.rms_m_s2()[s]), fmt(100 * ms[s] / before.total_mean_square_m2_s4)] for s in ms.index]
    header = ["source", "RMS before (m/s²)" if after is not None else "RMS (m/s²)", "% of mean square"]
    if after is not None:
        rows = [[*r, fmt(change.loc[r[0], "rms_after_m_s2"]), fmt(change.loc[r[0], "change_percent"])] for r in rows]
        rows.append(["total", fmt(before.total_rms_m_s2), "100", fmt(after.total_rms_m_s2),
                     fmt(change.loc["total", "change_percent"])])  # fmt: skip
        header += ["RMS after (m/s²)", "change (%)"]
    else:
        rows.append(["total", fmt(before.total_rms_m_s2), "100"])
    doc.add(KeepTogether([doc.table_heading(f"Source contributions at {markup(before.point)}", st),
                          table(header, rows, st)]))  # fmt: skip
    results = {"before" if after is not None else "model": before, **({"after": after} if after is not None else {})}
    doc.add_figure("contributions", contributions_figure(results),
                   "Mean square per 1/3-octave band, stacked by source (road, F5-F8), at the compared point.", st)
