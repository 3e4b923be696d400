"""Report section: ISO 2631-1 whole-body vibration of the recording's X/Y/Z channels (``toolkit.comfort``)."""

from __future__ import annotations

import warnings

import numpy as np
from reportlab.lib.units import mm
from reportlab.platypus import CondPageBreak, KeepTogether, Paragraph

from harvib.base.errors import HarvibError
from reports.figures import _figure, envelope, report_style
from reports.pdf import TEXT_WIDTH, ReportDocument, markup, table
from toolkit.timeseries import Signal

TITLE = "Whole-body vibration (ISO 2631-1, Directive 2002/44/EC)"
AXIS_STYLE = {"X": {"color": "black", "linestyle": "-"}, "Y": {"color": "0.45", "linestyle": "--"},
              "Z": {"color": "#c0392b", "linestyle": ":"}}  # fmt: skip


def comfort_numbers(inp, *, posture: str = "seated", exposure_h: float = 8.0):
    """(ComfortResult with each axis's running RMS, {axis: channel name}) of the axis channels in m/s², or None
    when the recording has no X/Y/Z acceleration channel."""
    from toolkit.comfort import comfort_metrics, is_seat_label

    rec = inp.recording
    axes, names, seat = {}, {}, True
    for axis in ("X", "Y", "Z"):
        on_axis = [c for c in rec.channels if c.axis == axis]
        if len(on_axis) != 1:
            continue
        try:
            data = Signal.from_channel(on_axis[0], fs_hz=rec.fs, where=inp.recording_name).in_si().data
        except HarvibError:
            continue  # not an acceleration
        axes[axis], names[axis] = np.asarray(data), on_axis[0].name
        seat = seat and is_seat_label(on_axis[0].name, on_axis[0].description)
    if not axes:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = comfort_metrics(
            axes, rec.fs, posture=posture, exposure_h=exposure_h, seat=seat, keep_running=True
        )
    return res, names


def comfort_figure(t, res):
    """Running RMS of each weighted axis (``res.axes[a].running_m_s2``, a_w dashed) and A(8)/daily VDV against
    the directive's values."""
    from toolkit.comfort import EU_A8_ACTION_M_S2, EU_A8_LIMIT_M_S2, EU_VDV_ACTION_M_S175, EU_VDV_LIMIT_M_S175

    with report_style():
        fig = _figure(2.9)
        ax, ax_a8, ax_vdv = fig.subplots(1, 3, width_ratios=[3.2, 1, 1])
        for axis, a in res.axes.items():
            style = AXIS_STYLE[axis]
            ax.plot(*envelope(t, a.running_m_s2), label=f"{axis} (a_w {a.aw_m_s2:.3g}, MTVV {a.mtvv_m_s2:.3g})",
                    linewidth=0.7, **style)  # fmt: skip
            ax.axhline(a.aw_m_s2, linewidth=0.5, color=style["color"], linestyle="-.")
        ax.set_xlabel("time (s)")
        ax.set_ylabel("running RMS, 1 s (m/s²)")
        ax.set_xlim(t[0], t[-1])
        ax.legend(loc="upper right")
        for a, value, action, limit, label, unit in ((ax_a8, res.a8_m_s2, EU_A8_ACTION_M_S2, EU_A8_LIMIT_M_S2, "A(8)", "m/s²"),
                                                     (ax_vdv, res.vdv_daily_m_s175, EU_VDV_ACTION_M_S175,
                                                      EU_VDV_LIMIT_M_S175, "daily VDV", "m/s^1.75")):  # fmt: skip
            a.bar([label], [value], facecolor="0.55", edgecolor="black")
            a.axhline(action, color="black", linestyle="--", linewidth=0.7, label=f"action {action:g}")
            a.axhline(limit, color="black", linestyle="-", linewidth=0.9, label=f"limit {limit:g}")
            a.set_ylabel(f"{label} ({unit})")
            a.set_ylim(0, max(value, limit) * 1.15)
            a.legend(loc="upper left", fontsize=6)
        fig.suptitle(
            "Whole-body vibration: running RMS and daily exposure"
            + ("" if res.seat else f" ({res.location}: if a person sat here)")
        )
    return fig


def comfort_section(doc: ReportDocument, inp, st, numbers, *, number: int) -> None:
    """Per-axis a_w, crest factor, MTVV, VDV, ratios; a_v, A(8), daily VDV and their status; the figure."""
    from reports.sections import fmt

    res, names = numbers
    doc.add(CondPageBreak(120 * mm), Paragraph(f"{number}. {TITLE}", st["h1"]))
    doc.add(
        Paragraph(
            markup(
                f"Frequency-weighted accelerations of {', '.join(f'{a} = {n}' for a, n in names.items())} at the sensor "
                + (
                    f"position, a {res.posture} person's {'seat surface' if res.posture == 'seated' else 'floor'} (the channels "
                    "name a seat) "
                    if res.seat
                    else f"position, which is {res.location}: the numbers are what a {res.posture} person would feel if "
                    "placed there, not a measured exposure, and Annex B is not assessed "
                )
                + f"(weightings Wd on x, y and Wk on z, clause 8.2; digital filters within 0.05 dB of Annex A). "
                f"{res.duration_s:g} s at {res.fs:g} Hz; daily exposure {res.exposure_h:g} h. a_v uses k = 1 (clause 8.2); "
                "A(8) and the daily VDV use 1.4 on x and y (Directive 2002/44/EC Annex A)."
            ),
            st["body"],
        )
    )
    rows = [[a, r.weighting, fmt(r.aw_m_s2), fmt(r.crest), fmt(r.mtvv_m_s2), fmt(r.vdv_m_s175), fmt(r.mtvv_ratio),
             fmt(r.vdv_ratio)] for a, r in res.axes.items()]  # fmt: skip
    doc.add(KeepTogether([
        doc.table_heading("ISO 2631-1 metrics per axis", st),
        table(["axis", "weighting", "a_w (m/s²)", "crest factor", "MTVV (m/s²)", "VDV (m/s^1.75)", "MTVV/a_w",
               "VDV/(a_w T^1/4)"], rows, st, numeric_from=2),
    ]))  # fmt: skip
    summary = [
        ["a_v (vector sum, clause 6.5)", "m/s²", fmt(res.av_m_s2), " / ".join(res.comfort) + " (Annex C)"],
        [f"A(8) for {res.exposure_h:g} h (axis {res.a8_axis})", "m/s²", fmt(res.a8_m_s2),
         f"{res.a8_status} (action 0.5, limit 1.15)"],
        [f"daily VDV (axis {res.vdv_daily_axis})", "m/s^1.75", fmt(res.vdv_daily_m_s175),
         f"{res.vdv_status} (action 9.1, limit 21)"],
    ]  # fmt: skip
    if res.health is not None:
        summary += [[f"Annex B zone, eq. {eq} ({res.health.exposure_h:g} h, axis {res.health.axis})", "m/s²",
                     fmt(res.health.aw_m_s2), f"{res.health.status(eq)} ({lo:.3g}-{hi:.3g})"]
                    for eq, (lo, hi) in res.health.bounds_m_s2.items()]  # fmt: skip
    summary = [[*r[:3], Paragraph(markup(r[3]), st["cell"])] for r in summary]  # the assessment wraps
    doc.add(KeepTogether([
        doc.table_heading("Vector sum and daily exposure", st),
        table(["quantity", "unit", "value", "assessment"], summary, st, numeric_from=2,
              col_widths=[55 * mm, 18 * mm, 20 * mm, TEXT_WIDTH - 93 * mm]),
    ]))  # fmt: skip
    if res.health is None:
        doc.add(Paragraph(markup(res.health_text + "."), st["small"]))
    for w in res.warnings:
        doc.add(Paragraph("• " + markup(w), st["small"]))
    t = np.arange(next(iter(res.axes.values())).running_m_s2.size) / res.fs
    doc.add_figure(
        "comfort",
        comfort_figure(t, res),
        "Running RMS (1 s, linear integration, ISO 2631-1 6.3.1) of each weighted axis with its a_w "
        "(dash-dot); A(8) and daily VDV against the directive's action (dashed) and limit (solid) values.",
        st,
    )
