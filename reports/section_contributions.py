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
    """(before, after or None, change table or None, point, road, modal identification or None) or None when
    no model/point is known."""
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
    road = (
        exc if isinstance(exc, RoadExcitation) and exc.method == "filtered_white_noise" else RoadExcitation()
    )
    fs = inp.recording.fs
    if inp.optimization is not None and inp.optimization.best:
        before, after, change = design_change(
            model, model.with_params(inp.optimization.best), point, road, fs=fs
        )
    else:
        before, after, change = source_contributions(model, point, road, fs=fs), None, None
    return before, after, change, point, road, modal_numbers(inp, model, point)


MODAL_POINTS = (("frame", 3.5, 0.0), ("frame", 0.6, -1.0), ("frame", 0.6, 1.0))
MODAL_MIN_AVERAGES = 12


def modal_numbers(inp, model, point):
    """(identification, mode table, points, resolution) of pLSCF on the simulated run's road-input FRFs at the
    compared point and three frame points, or None without a simulated road."""
    from harvib.base.errors import HarvibError
    from toolkit import transfer

    sim = inp.simulation
    if sim is None or sim.road is None or sim.road.shape[1] == 0:
        return None
    q = sim.road.iloc[:, 0].to_numpy()
    if not np.any(q):
        return None
    points = [tuple(point), *(p for p in MODAL_POINTS if tuple(p) != tuple(point))]
    resolution = max(
        0.05, (MODAL_MIN_AVERAGES + 1) / 2 / (q.size / sim.fs)
    )  # 50 % overlap: 2T/L - 1 segments
    try:
        resp = [transfer.frf(q, sim.point_acceleration(*p), sim.fs, resolution_hz=resolution) for p in points]
        ident = transfer.identify(resp, fmin_hz=0.5, fmax_hz=12.0)
        table = transfer.mode_table(resp, model, points, identification=ident)
    except HarvibError:
        return None
    summed = np.sqrt(sum(np.abs(r.h1) ** 2 for r in resp))
    return ident, table, points, resp[0].resolution_hz, resp[0].freq_hz, summed


def stabilisation_figure(ident, freq_hz, summed):
    """Stabilisation diagram: poles per order (stable filled), selected modes dashed, Σ|H1| on a log axis."""
    with report_style():
        fig = _figure(2.8)
        ax = fig.subplots()
        d = ident.diagram
        new, stable = d[~d["stable"]], d[d["stable"]]
        ax.scatter(new["frequency_hz"], new["order"], s=8, facecolors="none", edgecolors="0.55", linewidths=0.5,
                   label="pole")  # fmt: skip
        ax.scatter(stable["frequency_hz"], stable["order"], s=9, color="black", label="stable pole")
        for m in ident.modes:
            ax.axvline(m.frequency_hz, color="black", linestyle="--", linewidth=0.6)
        ax.set_xlim(ident.fmin_hz, ident.fmax_hz)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("model order")
        twin = ax.twinx()
        band = (freq_hz >= ident.fmin_hz) & (freq_hz <= ident.fmax_hz)
        twin.semilogy(freq_hz[band], summed[band], color="0.35", linewidth=0.7, label="Σ|H1|² ^½")
        twin.set_ylabel("|H1| ((m/s²)/m)")
        ax.legend(loc="upper left", fontsize=6)
        fig.suptitle("Stabilisation diagram (pLSCF) of the simulated road-input FRFs")
    return fig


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

    before, after, change, point, road, modal = numbers
    doc.add(CondPageBreak(120 * mm), Paragraph(f"{number}. {TITLE}", st["h1"]))
    doc.add(Paragraph(markup(
        f"Mean square of the vertical acceleration at {before.point} of the model from the ISO 8608 road "
        f"(class {road.road_class}, G_q(n0) = {road.gq_n0:.3g} m³, {road.speed_m_s:g} m/s, tracks {road.tracks}) and from "
        f"each internal source, exact in the frequency domain at fs = {before.fs:g} Hz (toolkit.contributions: the "
        "sampled road PSD integrated per band, the sources' lines as phasors; the parts add up to the stationary "
        "Lyapunov mean square)." + (" Before and after the optimisation's parameters." if after is not None else "")),
        st["body"]))  # fmt: skip
    from toolkit.paper import internal_sources_note

    for note in [n for n in (internal_sources_note(before_model(inp)),) if n] + list(before.notes):
        doc.add(Paragraph("• " + markup(note), st["small"]))
    ms = before.mean_square_m2_s4
    rows = [
        [s, fmt(before.rms_m_s2()[s]), fmt(100 * ms[s] / before.total_mean_square_m2_s4)] for s in ms.index
    ]
    header = ["source", "RMS before (m/s²)" if after is not None else "RMS (m/s²)", "% of mean square"]
    if after is not None:
        rows = [
            [*r, fmt(change.loc[r[0], "rms_after_m_s2"]), fmt(change.loc[r[0], "change_percent"])]
            for r in rows
        ]
        rows.append(["total", fmt(before.total_rms_m_s2), "100", fmt(after.total_rms_m_s2),
                     fmt(change.loc["total", "change_percent"])])  # fmt: skip
        header += ["RMS after (m/s²)", "change (%)"]
    else:
        rows.append(["total", fmt(before.total_rms_m_s2), "100"])
    doc.add(KeepTogether([doc.table_heading(f"Source contributions at {markup(before.point)}", st),
                          table(header, rows, st)]))  # fmt: skip
    results = {
        "before" if after is not None else "model": before,
        **({"after": after} if after is not None else {}),
    }
    doc.add_figure(
        "contributions",
        contributions_figure(results),
        "Mean square per 1/3-octave band, stacked by source (road, F5-F8), at the compared point.",
        st,
    )
    if modal is not None:
        modal_section(doc, st, modal)


def before_model(inp):
    """The model the report's contributions use (the simulation's, else the expected or the BO run's)."""
    if inp.simulation is not None:
        return inp.simulation.model
    if inp.expected_model is not None:
        return inp.expected_model
    return inp.optimization.model if inp.optimization is not None else None


def modal_section(doc: ReportDocument, st, modal) -> None:
    """The pLSCF stabilisation diagram of the simulated run and its modes against the model's."""
    from reports.sections import fmt
    from toolkit import modal_id

    ident, tab, points, resolution, freq, summed = modal
    doc.add(Paragraph(markup(
        f"Modal identification of the simulated run: H1 of the vertical acceleration at "
        f"{', '.join(f'{b}:{lo:g}:{la:g}' for b, lo, la in points)} per road elevation ({resolution:.3g} Hz bins), "
        f"poly-reference LSCF between {ident.fmin_hz:g} and {ident.fmax_hz:g} Hz, orders 1-"
        f"{int(ident.diagram['order'].max()) if len(ident.diagram) else 0}; {modal_id.selection_rule().replace('ζ', 'zeta')} "
        "(toolkit.modal_id). Identified and model modes pair one to one within 25 % in frequency, MAC against "
        "the model's shape at these points. A short record gives few averages and a coarse resolution: fewer "
        "modes pass."), st["body"]))  # fmt: skip
    rows = [[str(i), fmt(r["measured_frequency_hz"]), fmt(r["measured_damping_ratio"]),
             "-" if np.isnan(r["model_mode"]) else str(int(r["model_mode"])),
             "-" if np.isnan(r["model_frequency_hz"]) else fmt(r["model_frequency_hz"]),
             "-" if np.isnan(r["model_damping_ratio"]) else fmt(r["model_damping_ratio"]),
             "-" if "mac" not in r or np.isnan(r["mac"]) else fmt(r["mac"])] for i, r in tab.iterrows()]  # fmt: skip
    if rows:
        doc.add(KeepTogether([doc.table_heading("Identified modes against the model's", st),
                              table(["mode", "f_n (Hz)", "zeta", "model mode", "model f_n (Hz)", "model zeta", "MAC"],
                                    rows, st)]))  # fmt: skip
    else:
        doc.add(Paragraph(markup("No pole passes the selection in this record."), st["small"]))
    doc.add_figure(
        "stabilisation",
        stabilisation_figure(ident, freq, summed),
        "Stabilisation diagram: poles of each pLSCF model order (stable: filled), the selected modes "
        "(dashed) and the root-sum-square of |H1| over the points.",
        st,
    )
