"""The report's sections as platypus flowables and figures; numbers come from the toolkit, never from here."""

from __future__ import annotations

import math
import shlex
import warnings
from collections.abc import Mapping, Sequence
from datetime import datetime, timezone

import numpy as np
import pandas as pd
from reportlab.lib.units import mm
from reportlab.platypus import CondPageBreak, KeepTogether, PageBreak, Paragraph

import harvib
from harvib.base.numeric import format_se, format_with_se
from harvib.base.units import SI_ACCELERATION
from reports import figures, section_verdict
from reports.inputs import ReportInputs, text_sha256
from reports.pdf import TEXT_WIDTH, ReportDocument, markup, spacer, table
from toolkit.signals import time_stats
from toolkit.spectra import amplitude_spectrum, spectrogram, welch_psd

# Rows of the measured statistics table: (TimeStats field, label, has the channel's unit).
STAT_ROWS = (
    ("max", "maximum", True),
    ("min", "minimum", True),
    ("mean", "mean", True),
    ("median", "median", True),
    ("peak_to_peak", "peak-to-peak", True),
    ("rms", "RMS", True),
    ("std", "standard deviation", True),
    ("crest_factor", "crest factor", False),
    ("kurtosis", "kurtosis (Pearson)", False),
    ("skewness", "skewness", False),
    ("t_max_s", "time of maximum", "s"),
    ("t_min_s", "time of minimum", "s"),
)
STATS_COLUMNS_PER_TABLE = 4
DOF_LABELS = {"x1": "frame (x1)", "x4": "soil-cutting disc (x4)", "x6": "lifting chain (x6)"}

IN_MEMORY = "memory (not saved to a file)"  # where a run given to build_report in memory is


def fmt(value, digits: int = 4) -> str:
    """How every number is printed: 4 significant digits (``digits``: fewer where the number is no more
    certain, e.g. a model's RMS on one road realisation), plain notation from 1e-4 to 1e6, ASCII minus,
    'n/a' for NaN."""
    if value is None:
        return "n/a"
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return str(int(value))
    v = float(value)
    if not math.isfinite(v):
        return "n/a"
    if v == 0:
        return "0"
    magnitude = math.floor(math.log10(abs(v)))
    if digits < 4:  # round to the digits first (2.96 -> 3.0), then print as below
        v = float(f"{v:.{digits}g}")
        magnitude = math.floor(math.log10(abs(v)))
    if -4 <= magnitude < 6:
        text = f"{v:.{max(0, digits - 1 - magnitude)}f}"
    else:
        text = f"{v:.{digits - 1}e}"
    return "0" if text.lstrip("-").strip("0.") == "" else text


def _p(text: str, st, style: str = "body") -> Paragraph:
    return Paragraph(text, st[style])


def _kv_table(rows: Sequence[tuple[str, str]], st) -> object:
    data = [(k, Paragraph(markup(v), st["mono"] if _looks_like_hash(v) else st["cell"])) for k, v in rows]
    t = table(["item", "value"], data, st, col_widths=[42 * mm, TEXT_WIDTH - 42 * mm], numeric_from=99)
    return t


def _looks_like_hash(v: str) -> bool:
    return len(v) == 64 and all(c in "0123456789abcdef" for c in v)


# ---------------------------------------------------------------------------------------- title page
def title_section(doc: ReportDocument, inp: ReportInputs, st, *, summary: Mapping, command: str,
                  generated_at: datetime) -> None:  # fmt: skip
    """Title block: everything needed to find the data and reproduce the numbers."""
    rec = inp.recording
    doc.add(_p("Vibration validation report", st, "title"))
    doc.add(_p(markup(f"campaign {inp.campaign}, recording {inp.recording_name}"), st, "subtitle"))
    start = rec.start_time.isoformat(sep=" ") if rec.start_time is not None else "not in the export"
    rows = [
        ("campaign (store)", f"{inp.campaign} ({inp.store_path})"),
        ("recording", inp.recording_name + (f" (position {inp.position})" if inp.position else "")),
        ("date and start time", start),
        ("duration, sample rate", f"{rec.duration_s:g} s, {rec.fs:g} Hz ({rec.n_samples} samples)"),
        ("channels", ", ".join(f"{c.name} [{c.unit or '-'}, axis {c.axis or '-'}]" for c in rec.channels)),
        ("analysed channel", f"{inp.channel.name} ({inp.channel.description or 'no description'})"),
        ("source file", rec.source_path or "unknown"),
        ("source format", rec.source_format),
        ("source SHA-256", rec.sha256 or "unknown"),
        ("harvib version", harvib.__version__),
        ("report generated", generated_at.astimezone(timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")),
    ]
    model = inp.simulation.model if inp.simulation is not None else inp.expected_model
    if model is not None:
        rows += [
            ("model", f"{model.name} ({model.source_path})"),
            ("model file SHA-256", text_sha256(model.text)),
        ]
        if model.overrides:
            rows.append(
                ("parameter overrides", ", ".join(f"{k} = {fmt(v)}" for k, v in model.overrides.items()))
            )
    if inp.simulation is not None:
        sim = inp.simulation
        exc = sim.excitation.to_dict()
        exc_text = ", ".join(f"{k} = {v}" for k, v in exc.items() if v is not None)
        rows += [
            ("simulation run", f"{sim.name or '-'} in {inp.sim_path or IN_MEMORY}"),
            (
                "simulation settings",
                f"{sim.fs:g} Hz, {sim.duration_s:g} s, seed {sim.seed}, internal sources "
                f"{'on' if sim.internal_sources else 'off'}",
            ),  # fmt: skip
            ("excitation", exc_text),
            ("compared signal", inp.simulated.description),
        ]
    if inp.optimization is not None:
        rows.append(("optimisation run", f"{inp.bo_name or '-'} in {inp.bo_path or IN_MEMORY}"))
    rows.append(("command", command))
    doc.add(_kv_table(rows, st), spacer(4))

    if summary.get("verdict_result") is not None:
        doc.add(
            *section_verdict.verdict_box(
                summary["verdict_result"], st, context=validation_context(inp), compact=True
            )
        )
    else:
        doc.add(_p("No simulation given: measurement only, no model verdict.", st))
    if summary.get("key_numbers"):
        rows = [[label, context, unit, value] for label, context, unit, value in summary["key_numbers"]]
        doc.add(KeepTogether([_p("Key numbers", st, "h2"),
                              table(["quantity", "belongs to (excitation, point)", "unit", "value"], rows, st,
                                    numeric_from=3,
                                    col_widths=[50 * mm, 74 * mm, 12 * mm, TEXT_WIDTH - 136 * mm])]))  # fmt: skip
    from reports.section_appendix import page_one_line  # the notes themselves are in the appendix

    if (line := page_one_line(inp)) is not None:
        doc.add(_p(markup(line), st, "small"))
    # one paragraph, so that page 1 holds it whole however many sections the report has
    doc.add(
        _p("Contents", st, "h2"), _p(" · ".join(markup(line) for line in summary["sections"]), st, "small")
    )


def excitation_text(exc: Mapping) -> str:
    """'road class D, 0.58 m/s' / 'pulse 1 m, 0.5 s at 2 s' / 'no ground input' from an excitation's to_dict."""
    kind = exc.get("kind", "?")
    if kind == "road":
        return f"road class {exc.get('road_class', '?')}, {exc.get('speed_m_s', math.nan):g} m/s"
    if kind == "pulse":
        amplitude, width, delay = (exc.get(k, math.nan) for k in ("amplitude_m", "width_s", "delay_s"))
        return f"pulse {amplitude:g} m, {width:g} s at {delay:g} s"
    return "no ground input" if kind == "none" else str(kind)


def measured_context(inp: ReportInputs) -> str:
    where = f" at {inp.position}" if inp.position else ""
    return f"measurement, channel {inp.channel.name}{where}"


def validation_context(inp: ReportInputs, *, short: bool = False) -> str:
    """Which excitation and which point the validation numbers belong to."""
    sim = inp.simulation
    exc = sim.excitation.to_dict()
    what = "road validation" if exc.get("kind") == "road" else f"{exc.get('kind')} validation"
    text = f"{what}: {excitation_text(exc)}; simulated {inp.simulated.label}"
    return text if short else f"{text} vs measured {inp.channel.name}, {sim.fs:g} Hz, seed {sim.seed}"


def optimisation_context(inp: ReportInputs) -> str:
    """Which excitation and which points the optimisation numbers belong to."""
    s = inp.optimization.settings
    exc = s.get("excitation", {})
    exc = exc if isinstance(exc, Mapping) else {"kind": str(exc)}
    return f"{exc.get('kind', '?')} optimisation: {excitation_text(exc)}, {s.get('fs', math.nan):g} Hz; DOF at its centre of mass"


def key_numbers(inp: ReportInputs, stats: Mapping, comparison: Mapping | None, opt: Mapping | None,
                tolerance_percent: float | None) -> list[tuple[str, str, str, str]]:  # fmt: skip
    """The handful of numbers a reader wants first: (quantity, what it belongs to, unit, formatted value)."""
    ch = inp.channel
    u = ch.unit or "-"
    st = stats[ch.name]
    meas = measured_context(inp)
    rows = [(f"RMS of measured {ch.name}", meas, u, fmt(st["rms"])),
            (f"peak-to-peak of measured {ch.name}", meas, u, fmt(st["peak_to_peak"]))]  # fmt: skip
    if comparison is not None:
        cmp = comparison["comparison"]
        val = validation_context(inp, short=True)
        rows += [
            (f"RMS of simulated {inp.simulated.label}", val, SI_ACCELERATION, fmt(cmp.simulated.rms)),
            ("RMS error (of measured)", val, "%", fmt(comparison["rms_error_percent"])),
            ("RMS error limit of the verdict", val, "%", f"{tolerance_percent:g}"),
        ]
    if opt is not None:
        ctx = optimisation_context(inp)
        rows.append(("objective J, baseline → optimised", ctx, "m/s²", f"{fmt(opt['baseline_objective'])} → "
                                                                        f"{fmt(opt['best_objective'])}"))  # fmt: skip
        for d, v in opt["rms"].items():
            rows.append((f"RMS of {DOF_LABELS.get(d, d)}, baseline → optimised", ctx, "m/s²",
                         f"{fmt(v['before'])} → {fmt(v['after'])} ({fmt(v['change_percent'])} %)"))  # fmt: skip
    return rows


# ---------------------------------------------------------------------------------------- measurement
def measured_stats(inp: ReportInputs) -> dict[str, dict]:
    """time_stats of every plotted channel (the numbers the statistics table prints)."""
    fs = inp.recording.fs
    chans = list(inp.plot_channels)
    if inp.channel not in chans:
        chans.append(inp.channel)
    return {c.name: time_stats(c.data, fs, unit=c.unit).to_dict() for c in chans}


def stats_table_rows(stats: Mapping[str, Mapping]) -> list[list[str]]:
    """[label, unit, value per channel…] rows, values formatted with :func:`fmt`."""
    names = list(stats)
    units = {n: stats[n].get("unit", "") for n in names}
    common_unit = units[names[0]] if len(set(units.values())) == 1 else None
    rows = []
    for key, label, has_unit in STAT_ROWS:
        unit = (
            has_unit if isinstance(has_unit, str) else ((common_unit or "header") if has_unit else "-")
        )  # mixed units: each header names its own
        rows.append([label, unit or "-", *[fmt(stats[n][key]) for n in names]])
    return rows


FIRST_SECTION_MIN_SPACE = 200 * mm  # less room than this left on the page: section 1 starts a new one


def measurement_section(doc: ReportDocument, inp: ReportInputs, st, stats: Mapping[str, Mapping],
                        *, number: int, psd_resolution_hz: float, spectrogram_resolution_hz: float) -> None:  # fmt: skip
    rec, ch = inp.recording, inp.channel
    # the first section after the title page: a new page, unless the title page's last lines (its contents)
    # ran over onto one that is otherwise empty, which would stay blank
    doc.add(CondPageBreak(FIRST_SECTION_MIN_SPACE), _p(f"{number}. Measurement", st, "h1"))
    doc.add(
        _p(
            f"Recording {markup(inp.recording_name)}: {rec.n_samples} samples at {rec.fs:g} Hz ({rec.duration_s:g} s). "
            "Statistics over the whole record, no detrending or filtering (toolkit.signals.time_stats: population "
            "standard deviation, Pearson kurtosis, crest factor = peak |x| / RMS).",
            st,
        )
    )
    names = list(stats)
    for k in range(0, len(names), STATS_COLUMNS_PER_TABLE):
        part = {n: stats[n] for n in names[k : k + STATS_COLUMNS_PER_TABLE]}
        header = ["statistic", "unit", *[f"{n} ({stats[n].get('unit') or '-'})" for n in part]]
        n_cols = len(part) if len(names) <= STATS_COLUMNS_PER_TABLE else STATS_COLUMNS_PER_TABLE
        widths = [38 * mm, 18 * mm] + [(TEXT_WIDTH - 56 * mm) / n_cols] * len(part)
        more = f" ({k // STATS_COLUMNS_PER_TABLE + 1})" if len(names) > STATS_COLUMNS_PER_TABLE else ""
        doc.add(
            KeepTogether(
                [
                    doc.table_heading(f"Time-domain statistics per channel{more}", st),
                    table(header, stats_table_rows(part), st, col_widths=widths, numeric_from=2),
                ]
            )
        )
    doc.add(spacer(4))

    frame = pd.DataFrame(
        {c.name: c.data for c in inp.plot_channels}, index=pd.Index(rec.time(), name="time (s)")
    )
    units = {c.name: c.unit for c in inp.plot_channels}
    doc.add_figure("time", figures.time_signals_figure(frame, units, "Measured acceleration"),
                   f"Time histories of {', '.join(frame.columns)} ({markup(inp.recording_name)}).", st)  # fmt: skip

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # short records clamp the resolution; the figure states what was used
        amp = amplitude_spectrum(ch.data, rec.fs, unit=ch.unit)
        psd = welch_psd(ch.data, rec.fs, resolution_hz=psd_resolution_hz, unit=ch.unit)
        spec = spectrogram(ch.data, rec.fs, resolution_hz=spectrogram_resolution_hz)
    doc.add(CondPageBreak(120 * mm))
    doc.add_figure("spectra", figures.spectra_figure(amp, psd, ch.name, ch.unit, f"Spectra of {ch.name}"),
                   f"Amplitude spectrum and Welch PSD of {markup(ch.name)} with its "
                   f"{psd.attrs['confidence']:.0%} chi-square confidence band.", st)  # fmt: skip
    doc.add_figure("spectrogram", figures.spectrogram_figure(spec, ch.name, ch.unit, f"Spectrogram of {ch.name}"),
                   f"Spectrogram of {markup(ch.name)} ({spec.attrs['resolution_hz']:.3g} Hz bins, "
                   f"{spec.shape[1]} segments).", st)  # fmt: skip


# ---------------------------------------------------------------------------------------- validation
TABLE6_LABELS = {"peak-to-peak": "peak-to-peak value", "max": "maximum value", "min": "minimum value",
                 "RMS": "RMS value of acceleration"}  # fmt: skip
BAND_COLUMNS = (("lower_hz", "from (Hz)"), ("upper_hz", "to (Hz)"), ("measured_rms", "measured RMS ({u})"),
                ("simulated_rms", "simulated RMS ({u})"), ("rms_ratio", "sim/meas (-)"), ("ratio_db", "ratio (dB)"),
                ("coherence", "coherence (-)"))  # fmt: skip


def validation_section(doc: ReportDocument, inp: ReportInputs, st, comparison: Mapping, *, number: int,
                       verdict: str, tolerance_percent: float, psd_resolution_hz: float) -> None:  # fmt: skip
    ch, sim = inp.channel, inp.simulated
    cmp = comparison["comparison"]
    unit = SI_ACCELERATION
    doc.add(PageBreak(), _p(f"{number}. Model validation", st, "h1"))
    doc.add(_p(
        f"Measured {markup(ch.name)} against the simulated {markup(sim.description)} (run "
        f"{markup(inp.simulation.name)}), {cmp.measured.n} samples at {cmp.fs:g} Hz (toolkit.compare). "
        "Difference = |measured − simulated| as in the paper's Table 6. RMS error = |RMS(sim) − "
        "RMS(meas)| / RMS(meas) × 100 %; the paper divides by the simulated RMS instead "
        "(0.08/3.30 = 2.42 %), given here as the second figure." + (f" {markup(inp.unit_note)}" if inp.unit_note else ""),
        st))  # fmt: skip
    t6 = comparison["table"]
    rows = [[TABLE6_LABELS.get(label, label), fmt(r["measured"]), fmt(r["simulated"]), fmt(r["difference"])]
            for label, r in t6.iterrows()]  # fmt: skip
    rows.append(["RMS error, of measured (%)", "", "", fmt(comparison["rms_error_percent"])])
    rows.append(["RMS error, of simulated (%)", "", "", fmt(comparison["rms_error_percent_of_simulated"])])
    doc.add(KeepTogether([
        doc.table_heading("Time-domain characteristic parameters (paper Table 6 layout)", st),
        table(["parameter", f"measured ({unit})", f"simulated ({unit})", f"difference ({unit})"], rows, st,
              col_widths=[50 * mm] + [(TEXT_WIDTH - 50 * mm) / 3] * 3),
    ]))  # fmt: skip
    doc.add(
        KeepTogether(section_verdict.verdict_box(comparison["verdict"], st, context=validation_context(inp)))
    )
    if comparison.get("channels") is not None:
        doc.add(KeepTogether(channels_box(comparison["channels"], st)))

    aligned = cmp.signals()
    doc.add_figure(
        "overlay",
        figures.overlay_figure(aligned.index.to_numpy(), aligned.iloc[:, 0].to_numpy(), aligned.iloc[:, 1].to_numpy(),
                               unit=unit, labels=(cmp.label_measured, cmp.label_simulated),
                               title="Measured and simulated signals"),
        "Measured and simulated (Figure 8 style): min/max envelopes, grey measured, red simulated; zoom sample by sample.",
        st)  # fmt: skip
    doc.add(CondPageBreak(90 * mm))
    bars = t6.rename(index=TABLE6_LABELS)
    doc.add_figure(
        "bars",
        figures.parameter_bars_figure(bars, unit=unit, title="Time-domain parameters"),
        "Measured (hatched) and simulated (grey) time-domain parameters, paper Figure 9 style.",
        st,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        meas_psd = welch_psd(cmp.measured_signal, cmp.fs, resolution_hz=psd_resolution_hz, unit=unit)
        sim_psd = welch_psd(cmp.simulated_signal, cmp.fs, resolution_hz=psd_resolution_hz, unit=unit)
    doc.add_figure(
        "psd_overlay",
        figures.psd_overlay_figure(meas_psd, sim_psd, unit=unit, title="PSD overlay"),
        "Welch PSDs of the measured (solid) and simulated (dashed) signals with confidence bands.",
        st,
    )
    bands = comparison.get("bands")
    if bands is not None and len(bands):
        header = ["band", *[h.format(u=unit) for _, h in BAND_COLUMNS]]
        rows = [[str(label), *[f"{r[c]:g}" if c.endswith("_hz") else fmt(r[c]) for c, _ in BAND_COLUMNS]]
                for label, r in bands.iterrows()]  # fmt: skip
        doc.add(KeepTogether([
            doc.table_heading("RMS per frequency band, measured vs simulated (toolkit.compare.psd_ratio_by_band)", st),
            table(header, rows, st),
            _p(f"From Welch PSDs at {bands.attrs.get('resolution_hz', float('nan')):g} Hz. Coherence means something only "
               "when both records saw the same input at the same time; for an independent random-road realisation "
               "it is near zero by construction, and the RMS ratio per band says where the model is off.", st,
               "small"),
        ]))  # fmt: skip


# ---------------------------------------------------------------------------------------- excitation
def measured_sine_fit(inp: ReportInputs, max_duration_s: float):
    """toolkit.sines.fit_sines of the analysed channel's first ``max_duration_s`` (default detection settings)."""
    from toolkit.sines import fit_sines

    n = min(inp.recording.n_samples, max(16, int(round(max_duration_s * inp.recording.fs))))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the caveats are kept in fit.warnings and printed
        return fit_sines(inp.channel.data[:n], inp.recording.fs)


def excitation_section(doc: ReportDocument, inp: ReportInputs, st, fit, *, number: int) -> None:
    """Sine components of the measured channel, and the internal sources (sine sums) of the model file."""
    model = inp.simulation.model if inp.simulation is not None else inp.expected_model
    duration = fit.duration_s
    ch = inp.channel
    window = "" if fit.n == inp.recording.n_samples else f" over its first {duration:g} s"
    doc.add(CondPageBreak(90 * mm), _p(f"{number}. Excitation fits", st, "h1"))
    doc.add(
        _p(
            f"Sine components x(t) = c + Σ A sin(2π f t + φ) found in the measured {markup(ch.name)}{window} "
            f"(toolkit.sines.fit_sines: spectral peaks that stand out of the local noise floor, joint least squares, "
            f"standard errors from the Jacobian). Offset {fmt(fit.offset)} {markup(ch.unit)}, residual RMS "
            f"{fmt(fit.residual_rms)} {markup(ch.unit)}. A term whose period is not shorter than the {duration:g} s "
            f"record (f < 1/T = {fmt(1 / duration)} Hz) cannot be identified from it.",
            st,
        )
    )
    u = ch.unit or "-"
    # each value to the digits its standard error supports (15.36200 ± 0.00012 Hz, not 15.36)
    rows = [[str(i + 1), format_with_se(c.amplitude, c.amplitude_se), format_se(c.amplitude_se),
             format_with_se(c.frequency_hz, c.frequency_se_hz), format_se(c.frequency_se_hz), fmt(c.period_s),
             format_with_se(c.phase_rad, c.phase_se_rad), "yes" if c.resolvable else "no"]
            for i, c in enumerate(fit.components)]  # fmt: skip
    if rows:
        doc.add(KeepTogether([
            doc.table_heading(f"Sine components of the measured {markup(ch.name)}", st),
            table(["#", f"amplitude ({u})", f"± SE ({u})", "frequency (Hz)", "± SE (Hz)", "period (s)", "phase (rad)",
                   "resolvable"], rows, st),
        ]))  # fmt: skip
    else:
        doc.add(_p("No sine component stands out of the noise floor of the measured channel.", st))
    for w in fit.warnings:
        doc.add(_p("• " + markup(w), st, "small"))
    if model is None or not model.sources:
        return
    duration = inp.recording.duration_s
    rows = []
    for s in model.sources:
        for term in s.terms:
            f = term.frequency_hz
            # Model-file values are printed as written (inputs, not results); the period is computed.
            rows.append([s.name, s.body, f"{term.amplitude:g}", f"{f:g}", fmt(1 / f) if f > 0 else "inf",
                         f"{term.phase_rad:g}" + (f" at t = {s.phase_reference_s:g} s" if s.phase_reference_s else ""),
                         "yes" if f * duration > 1 else "no"])  # fmt: skip
    header = ["source", "body", f"amplitude ({model.sources[0].unit or 'N'})", "frequency (Hz)", "period (s)",
              "phase (rad)", "resolvable"]  # fmt: skip
    doc.add(spacer(3), KeepTogether([
        doc.table_heading(f"Internal excitation sources of model {markup(model.name)} (paper §2.1.1)", st),
        table(header, rows, st, numeric_from=2,
              col_widths=[18 * mm, 46 * mm, 24 * mm, 24 * mm, 22 * mm, 20 * mm, TEXT_WIDTH - 154 * mm]),
        _p(f"'resolvable': the term completes more than one period in the {duration:g} s record, so a record "
           "of this length could identify it.", st, "small"),
    ]))  # fmt: skip
    from toolkit.paper import internal_sources_note

    doc.add(_p("Force units: " + markup(internal_sources_note(model)) + ".", st, "small"))


# ---------------------------------------------------------------------------------------- optimisation
def optimisation_numbers(opt) -> dict:
    """Before/after parameters and RMS of the optimisation run (m/s²), changes absolute and in %."""
    dofs = [d for d in ("x1", "x4", "x6") if d in opt.best_rms and d in opt.baseline_rms] or list(
        opt.best_rms
    )
    rms_rows = {}
    for d in dofs:
        before, after = float(opt.baseline_rms[d]), float(opt.best_rms[d])
        rms_rows[d] = {"before": before, "after": after, "change": after - before,
                       "change_percent": 100 * (after - before) / before if before else math.nan}  # fmt: skip
    ranges = {r.name: (float(r.low), float(r.high)) for r in opt.space}
    params = {}
    for p, after in opt.best.items():
        before = float(opt.baseline_params.get(p, math.nan))
        low, high = ranges.get(p, (math.nan, math.nan))
        params[p] = {"before": before, "after": float(after), "low": low, "high": high,
                     "change_percent": 100 * (float(after) - before) / before if before else math.nan}  # fmt: skip
    from toolkit.optimize import bound_diagnostics

    diag = bound_diagnostics(opt)
    return {
        "params": params,
        "rms": rms_rows,
        "best_objective": float(opt.best_objective),
        "baseline_objective": float(opt.baseline_objective),
        "n_calls": int(opt.n_calls),
        "objective": opt.spec.describe(),
        "on_bounds": list(diag.on_bounds),
        "bound_message": diag.message,
        "sensitivity": diag.sensitivity.to_dict(orient="records"),
        "objective_unit": diag.objective_unit,
    }


def optimisation_section(
    doc: ReportDocument, inp: ReportInputs, st, numbers: Mapping, *, number: int
) -> None:
    opt = inp.optimization
    s = opt.settings
    doc.add(PageBreak(), _p(f"{number}. Optimisation", st, "h1"))
    exc = s.get("excitation", {})
    doc.add(
        _p(
            f"Run {markup(inp.bo_name or '-')} ({markup(str(s.get('method', '?')))}) "
            f"from {markup(inp.bo_path or IN_MEMORY)}: minimise J = "
            f"{markup(numbers['objective'])} (RMS in m/s²) over {len(numbers['params'])} parameters, "
            f"{numbers['n_calls']} evaluations, seed {s.get('seed', '?')}, excitation {markup(str(exc.get('kind', '?')))}, "
            f"{fmt(s.get('fs'))} Hz, engine {markup(str(s.get('engine', '?')))}. "
            f"J baseline {fmt(numbers['baseline_objective'])}, best {fmt(numbers['best_objective'])}.",
            st,
        )
    )
    units = _param_units(inp)
    rows = [[p, units.get(p, "-"), f"{fmt(v['low'])} to {fmt(v['high'])}", fmt(v["before"]), fmt(v["after"]),
             fmt(v["change_percent"])] for p, v in numbers["params"].items()]  # fmt: skip
    doc.add(KeepTogether([doc.table_heading("Connection parameters before and after optimisation", st),
                          table(["parameter", "unit", "search range", "baseline", "optimised", "change (%)"], rows, st,
                                numeric_from=2)]))  # fmt: skip
    if numbers.get("bound_message"):
        doc.add(_p(f"<b>Warning:</b> {markup(numbers['bound_message'])}.", st))
    if numbers.get("sensitivity"):
        dj = f"ΔJ per +10 % of range ({numbers['objective_unit']})"
        rows = [
            [r["parameter"], r["unit"], r["on bound"] or "-", fmt(r[dj]), r["difference"]]
            for r in numbers["sensitivity"]
        ]
        doc.add(
            KeepTogether(
                [
                    doc.table_heading("Sensitivity of J at the best point", st),
                    table(["parameter", "unit", "on bound", dj, "difference"], rows, st, numeric_from=3),
                ]
            )
        )
    rows = [[DOF_LABELS.get(d, d), fmt(v["before"]), fmt(v["after"]), fmt(v["change"]), fmt(v["change_percent"])]
            for d, v in numbers["rms"].items()]  # fmt: skip
    doc.add(KeepTogether([doc.table_heading("RMS acceleration before and after optimisation", st),
                          table(["DOF", "baseline (m/s²)", "optimised (m/s²)", "change (m/s²)", "change (%)"], rows,
                                st)]))  # fmt: skip
    doc.add(spacer(3))
    history = opt.history
    if history is not None and len(history):
        doc.add_figure("convergence",
                       figures.convergence_figure(history, baseline=numbers["baseline_objective"], title="Convergence"),
                       "Objective of each evaluation (circles), the best so far (line) and the baseline (dotted).",
                       st)  # fmt: skip
    before = {d: v["before"] for d, v in numbers["rms"].items()}
    after = {d: v["after"] for d, v in numbers["rms"].items()}
    doc.add_figure("rms_change", figures.rms_change_figure(before, after, DOF_LABELS, title="RMS changes"),
                   "RMS acceleration of frame, soil-cutting disc and lifting chain: baseline (hatched) and "
                   "optimised (grey).", st)  # fmt: skip


def _param_units(inp: ReportInputs) -> dict[str, str]:
    model = inp.simulation.model if inp.simulation is not None else inp.expected_model
    model = model or inp.optimization.model
    return {k: p.unit for k, p in model.parameters.items()}


def command_line(inp: ReportInputs, *, out_path, tolerance_percent: float, dof, sim_name, bo_name,
                 model_path) -> str:  # fmt: skip
    """The ``harvib report`` command that rebuilds this report (a run given in memory: ``SIM.h5``/``BO.h5``,
    the file it must be saved to first)."""
    parts = ["harvib", "report", inp.store_path, inp.recording_name, "--channel", inp.channel.name]
    if inp.simulation is not None:
        parts += ["--sim", inp.sim_path or "SIM.h5"] + (["--sim-name", sim_name] if sim_name else [])
        if dof not in (None, ""):  # else the point came from the recording's metadata, and will again
            parts += ["--dof", dof if isinstance(dof, str) else ":".join(str(v) for v in dof)]
        parts += ["--tolerance", f"{tolerance_percent:g}"]
    if inp.optimization is not None:
        parts += ["--bo", inp.bo_path or "BO.h5"] + (["--bo-name", bo_name] if bo_name else [])
    if model_path:
        parts += ["--model", str(model_path)]
    parts += ["--out", str(out_path)]
    return shlex.join(parts)


def now_utc() -> datetime:
    return datetime.now(timezone.utc)


def channels_box(result, st) -> list:
    """Every channel with its own point (``toolkit.compare_workflow.ModelComparison``): one row each, then the
    joint verdict and its rule."""
    rows = [
        [
            c.channel,
            c.target.value,
            fmt(c.comparison.measured.rms),
            fmt(c.comparison.simulated.rms),
            fmt(c.comparison.rms_error_percent),
            "PASS" if c.passed else "FAIL",
            "-" if c.false_fail_probability is None else f"{c.false_fail_probability:.2g}",
        ]
        for c in result.channels
    ]
    j = result.joint
    return [
        Paragraph(
            markup(
                f"Every channel with its own point ({len(rows)}), each judged by the same rule "
                "(toolkit.compare_workflow):"
            ),
            st["small"],
        ),
        table(
            [
                "channel",
                "point",
                "RMS measured (m/s²)",
                "RMS simulated (m/s²)",
                "RMS error (%)",
                "verdict",
                "false-fail p",
            ],
            rows,
            st,
            numeric_from=2,
        ),
        Paragraph(
            f"<b>Joint verdict: {'PASS' if j.passed else 'FAIL'}.</b> "
            + markup(f"{j.summary()}. Rule: {j.rule}."),
            st["small"],
        ),
    ]
