"""The day's report: every run of a campaign store in one PDF (``harvib report STORE --campaign --model M``).

Line 1: the campaign verdict, one goodness-of-fit test of the model against every compared run at
once, each run with its own fitted road level (``toolkit.campaign_verdict``). Then a summary table
of every run (metadata, statistics of the analysed channel, the road class estimated from the run
and the verdict of its comparison with the model at its own point and speed, ``toolkit.run_check``).
Then one page per run, then RMS against forward speed. A run whose
metadata lacks the point or the speed is listed and not compared (the table says how to set it);
nothing falls back to a default point. The PDF is written atomically like ``reports.build``.
"""

from __future__ import annotations

import io
import math
import os
import shlex
import warnings
from collections import Counter
from dataclasses import dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
from pypdf import PdfReader
from reportlab.lib.styles import ParagraphStyle
from reportlab.lib.units import mm
from reportlab.pdfbase.pdfmetrics import stringWidth
from reportlab.platypus import CondPageBreak, KeepTogether, PageBreak, Paragraph

import harvib
from harvib.base.errors import HarvibError, HarvibWarning
from harvib.base.units import SI_ACCELERATION
from reports import campaign_figures, figures
from reports.inputs import text_sha256
from reports.pdf import (
    TEXT_WIDTH,
    ReportDocument,
    ReportError,
    markup,
    spacer,
    styles,
    table,
    write_pdf,
)
from reports.sections import fmt, stats_table_rows
from toolkit.timeseries import Signal

__all__ = ["CampaignReportSummary", "RunRow", "build_campaign_report"]

METADATA_LABELS = {
    "point": "measurement point",
    "speed_m_s": "forward speed (m/s)",
    "field": "field",
    "condition": "condition",
    "notes": "notes",
}
# rows of reports.sections.STAT_ROWS shown on a run's page (the whole set is in the one-run report)
RUN_PAGE_STATS = ("maximum", "minimum", "mean", "RMS", "standard deviation", "crest factor", "kurtosis (Pearson)",
                  "skewness")  # fmt: skip


KEEP_TOGETHER_ROWS = 12  # a day table of at most this many runs moves whole to the next page if it must
DAY_TABLE_MIN_SPACE = 45 * mm  # a longer one starts where its heading, header and 4 rows fit


@dataclass(frozen=True, kw_only=True)
class RunRow:
    """One run of the day: its metadata, the analysed channel's statistics (m/s²) and the model check."""

    name: str
    label: str
    metadata: dict
    rms_m_s2: float = math.nan
    crest_factor: float = math.nan
    kurtosis: float = math.nan
    check: object | None = None  # toolkit.run_check.RunCheck
    evidence: object | None = None  # toolkit.campaign_verdict.RunEvidence: the run's part of the pooled test
    note: str = ""  # why it was not compared
    quality: object | None = None  # toolkit.quality.QualityReport (stored at ingest, else screened here)

    @property
    def unsafe(self) -> str:
        """'' or the sentence saying which findings make this run's verdict unsafe."""
        from toolkit.quality import unsafe_summary

        return unsafe_summary(self.quality)

    @property
    def verdict(self) -> str:
        return self.check.verdict if self.check is not None else ""

    def to_dict(self) -> dict:
        out = {"recording": self.name, "label": self.label, "metadata": self.metadata, "rms_m_s2": self.rms_m_s2,
               "crest_factor": self.crest_factor, "kurtosis": self.kurtosis, "verdict": self.verdict or None,
               "note": self.note, "quality": self.quality.to_json() if self.quality is not None else None,
               "verdict_unsafe": self.unsafe or None}  # fmt: skip
        if self.check is not None:
            c = self.check
            out.update({"gq_n0_m3": c.road.gq_n0_m3, "iso_class": c.road.iso_class,
                        "rms_error_percent": c.rms_error_percent, "worst_band_db": c.worst_band_db,
                        "simulated_rms_m_s2": float(c.comparison.simulated.rms)})  # fmt: skip
        return out


@dataclass(frozen=True, kw_only=True)
class CampaignReportSummary:
    """What the day's report holds (SI units)."""

    path: str
    pages: int
    channel: str
    tolerance_percent: float
    runs: tuple[RunRow, ...]
    campaign_verdict: object | None = None  # toolkit.campaign_verdict.CampaignVerdict; None: no run compared
    figures: tuple[str, ...] = field(default=())
    tables: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict:
        verdicts = Counter(r.verdict or "not compared" for r in self.runs)
        cv = self.campaign_verdict.to_dict() if self.campaign_verdict is not None else None
        return {"campaign_verdict": cv, "unsafe_runs": unsafe_runs(self.runs), "path": self.path,
                "pages": self.pages, "channel": self.channel,
                "tolerance_percent": self.tolerance_percent, "n_runs": len(self.runs), "verdicts": dict(verdicts),
                "runs": [r.to_dict() for r in self.runs], "figures": list(self.figures),
                "tables": list(self.tables)}  # fmt: skip


MODEL_DIGITS = 2  # significant digits of what the model gives on one road realisation (see _run_page)


def run_title(label: str) -> str:
    """``run03`` for a label that says it is a run already, else ``Run A`` (never "Run run03")."""
    return label if label.lower().startswith("run") else f"Run {label}"


def shared_text(key: str, value) -> str:
    """``field 7`` for field = "field 7" (never "field field 7"), else ``key value``."""
    text = str(value)
    return text if text.lower().startswith(key.lower()) else f"{key} {text}"


def verdict_headline(validation) -> str:
    """The run page's headline: PASS, or FAIL and the failing criteria with their values (so a failed band is
    not headlined by a passing RMS error); every criterion with its limit follows in the small print."""
    from toolkit.validation import verdict_rows

    rows = verdict_rows(validation)
    failed = [r for r in rows if r[3] == "FAIL"]
    if failed:
        return "FAIL: " + "; ".join(
            f"{name.split(' (')[0].split(', ')[0]} {value}" for name, value, _, _ in failed
        )
    return f"PASS: all {len(rows)} criteria (below)"


def short_labels(names: list[str]) -> list[str]:
    """Run labels without the prefix and suffix every name shares (cut at '_'): ``run01`` for
    ``2025-09-14_field3_run01_frontframe``; the full names when nothing is shared or a label would vanish."""
    if len(names) < 2:
        return list(names)
    parts = [n.split("_") for n in names]
    k = 0
    while all(len(p) > k + 1 for p in parts) and len({p[k] for p in parts}) == 1:
        k += 1
    j = 0
    while all(len(p) > k + j + 1 for p in parts) and len({p[-1 - j] for p in parts}) == 1:
        j += 1
    labels = ["_".join(p[k : len(p) - j]) for p in parts]
    return labels if all(labels) and len(set(labels)) == len(labels) else list(names)


def _check_out(out_path) -> Path:
    out = Path(out_path)
    if out.suffix.lower() != ".pdf":
        raise ReportError(f"out_path {out}: expected a file name ending in .pdf")
    if out.is_dir() or not out.parent.exists():
        raise ReportError(f"out_path {out}: expected a .pdf file in an existing folder")
    return out


def _metadata_dict(meta) -> dict:
    """The run metadata that is set, ``extra`` keys flattened after the known ones."""
    if meta is None:
        return {}
    from toolkit.quality import METADATA_KEY

    data = meta.to_json()
    extra = {
        k: v for k, v in (data.pop("extra", None) or {}).items() if k != METADATA_KEY
    }  # shown on its own
    return {k: v for k, v in {**data, **extra}.items() if v not in (None, "")}


def _run(store, name: str, label: str, info, model, channel: str, tolerance_percent: float, seed: int):
    """Statistics and model check of one run, or a row saying why it could not be compared."""
    from toolkit.campaign_verdict import run_evidence
    from toolkit.compare_workflow import channel_targets, compare_with_model, own_points
    from toolkit.quality import screen_recording, stated_full_scale, stored_report
    from toolkit.run_context import how_to_set, run_context
    from toolkit.signals import time_stats
    from toolkit.validation import ValidationSpec

    meta = getattr(info, "metadata", None)
    md = _metadata_dict(meta)
    rec = store.read_recording(name)
    quality = stored_report(info) or screen_recording(rec, name=name, full_scale=stated_full_scale(info, rec))
    try:
        ch = rec.channel(channel)
        data = Signal.from_channel(ch, fs_hz=rec.fs, where=f"{store.path}: recording {name!r}").in_si().data
    except HarvibError as exc:
        return rec, RunRow(name=name, label=label, metadata=md, note=f"not compared: {exc}", quality=quality)
    s = time_stats(data, rec.fs)
    base = {"name": name, "label": label, "metadata": md, "rms_m_s2": s.rms, "crest_factor": s.crest_factor,
            "kurtosis": s.kurtosis, "quality": quality}  # fmt: skip
    ctx = run_context(meta, recording=name, fs_hz=rec.fs)
    quoted = shlex.quote(name)
    if not ctx.point and ch.name not in own_points(meta):
        return rec, RunRow(
            **base, note=f"not compared: no measurement point ({how_to_set('point', recording=quoted)})"
        )
    speed = ctx.speed_m_s
    if speed is None or not speed > 0:
        return rec, RunRow(
            **base, note=f"not compared: no forward speed ({how_to_set('speed_m_s', recording=quoted)})"
        )
    try:
        target = channel_targets(meta, [ch.name], recording=name)[ch.name]
        point = target.value
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", HarvibWarning)  # a class outside A-H is printed as such
            sig = Signal(data=data, fs_hz=rec.fs, unit=SI_ACCELERATION, name=ch.name, axis=ch.axis)
            check = compare_with_model(
                [sig],
                {ch.name: target},
                model=model,
                context=ctx,
                road_fitted=True,
                spec=ValidationSpec(rms_error_max_percent=float(tolerance_percent)),
                seed=seed,
                measured_label=lambda s: f"{label}/{s.name}",
            ).first.check
    except HarvibError as exc:
        return rec, RunRow(**base, note=f"not compared: {exc}")
    try:
        evidence = run_evidence(model, data, rec.fs, point=point, speed_m_s=float(speed), name=label)
    except HarvibError as exc:  # too short for two bands of the valid band: left out of the pooled test
        return rec, RunRow(**base, check=check, note=f"not in the campaign verdict: {exc}")
    return rec, RunRow(**base, check=check, evidence=evidence)


def common_metadata(rows: list[RunRow], keys=("field", "condition")) -> dict:
    """The metadata of ``keys`` every run shares (said once above the table instead of in every row)."""
    out = {}
    for k in keys:
        values = {r.metadata.get(k, "") for r in rows}
        if len(rows) > 1 and len(values) == 1 and values != {""}:
            out[k] = values.pop()
    return out


def recording_days(infos) -> list[str]:
    """The distinct dates (YYYY-MM-DD) on which the runs started, for the title; none when no file had a start time."""
    return sorted({str(i.start)[:10] for i in infos if i.start})


def _summary_table(doc, rows: list[RunRow], st, channel: str):
    header = ["run", "point", "speed (m/s)", "field, condition", f"RMS {channel} ({SI_ACCELERATION})", "crest (-)",
              "kurt. (-)", "G_q(n0) (10⁻⁶ m³)", "class", "RMS error (%)", "worst band (dB)", "quality",
              "verdict"]  # fmt: skip
    shared = common_metadata(rows)
    body = []
    for r in rows:
        md, c = r.metadata, r.check
        where = ", ".join(str(md[k]) for k in ("field", "condition") if md.get(k) and k not in shared) or "-"
        body.append([
            r.label, md.get("point", "-"), f"{md['speed_m_s']:g}" if md.get("speed_m_s") is not None else "-", where,
            fmt(r.rms_m_s2), fmt(r.crest_factor), fmt(r.kurtosis), fmt(c.road.gq_n0_m3 * 1e6, MODEL_DIGITS) if c else "-",
            c.road.iso_class if c else "-", fmt(c.rms_error_percent, MODEL_DIGITS) if c else "-",
            fmt(c.worst_band_db, MODEL_DIGITS) if c else "-",
            _quality_cell(r), (c.verdict.upper() + (" (unsafe)" if r.unsafe else "")) if c else "not compared",
        ])  # fmt: skip
    small = {**st, "cell": ParagraphStyle("cell_small", parent=st["cell"], fontSize=6.5, leading=8)}
    # the run label on one line: its typeset width plus reportlab's 6 pt cell padding each side
    label_pt = max(stringWidth(r.label, small["cell"].fontName, small["cell"].fontSize) for r in rows) + 12
    widths = [0.0, 16, 12, 15, 13, 11, 11, 15, 11, 12, 12, 17, 0]  # mm; the label's and the verdict's below
    verdict_min_mm = 16.0  # "not compared", "FAIL (unsafe)" on one line
    widths[0] = min(TEXT_WIDTH / mm - sum(widths) - verdict_min_mm, max(12.0, label_pt / mm + 1))
    if all(row[3] == "-" for row in body):  # no field or condition tells the runs apart: no column for it
        for part in (header, widths, *body):
            del part[3]
    widths[-1] = TEXT_WIDTH / mm - sum(widths)
    for row in body:
        row[-2] = Paragraph(markup(row[-2]), small["cell"])
        row[-1] = Paragraph(row[-1], small["cell"])
    heading = doc.table_heading("Every run of the day", st)
    body_table = table(header, body, small, col_widths=[w * mm for w in widths],
                       numeric_from=header.index(f"RMS {channel} ({SI_ACCELERATION})"))  # fmt: skip
    if len(body) <= KEEP_TOGETHER_ROWS:
        return [KeepTogether([heading, body_table])]
    # a long day's table starts under the title page's contents and runs on (its header repeated), instead
    # of leaving page 1 blank below them; the heading never ends a page alone
    return [CondPageBreak(DAY_TABLE_MIN_SPACE), heading, body_table]


def _quality_cell(r: RunRow) -> str:
    """The day table's quality column: the number of findings and their kinds in words ('-' when none)."""
    from toolkit.quality import KINDS

    q = r.quality
    if q is None or not q.count:
        return "-"
    return f"{q.count}: {', '.join(KINDS.get(k, k) for k in q.kinds)}"


def quality_text(r: RunRow) -> str:
    """The run page's data-quality entry: each finding as kind on channel (span): value against its limit
    (``harvib quality`` prints the full sentences); 'not screened' or 'no findings'."""
    from toolkit.quality import KINDS

    q = r.quality
    if q is None:
        return "not screened"
    if not q.count:
        return "no findings (docs/quality.md)"

    def num(v: float, unit: str) -> str:
        return f"{v:.3g} {unit}".strip() if math.isfinite(v) else ""

    parts = []
    for f in q.findings:
        span = f"{f.start_s:.3g}–{f.end_s:.3g} s" if math.isfinite(f.end_s) else "whole record"
        limit = f", limit {num(f.threshold, f.unit)}" if math.isfinite(f.threshold) else ""
        parts.append(
            f"{KINDS.get(f.kind, f.kind)}{' on ' + f.channel if f.channel else ''} ({span}): "
            f"{num(f.value, f.unit)}{limit}"
        )
    return f"{q.count} finding(s): " + "; ".join(parts) + " (harvib quality explains each)"


def _run_page(doc, r: RunRow, rec, st, channel: str, psd_resolution_hz: float) -> None:
    from toolkit.signals import time_stats
    from toolkit.spectra import welch_psd

    doc.add(
        PageBreak(),
        Paragraph(markup(run_title(r.label) + (f": {r.name}" if r.name != r.label else "")), st["h1"]),
    )
    start = rec.start_time.isoformat(sep=" ") if rec.start_time is not None else "not in the export"
    kv = [
        ("duration, sample rate", f"{rec.duration_s:g} s, {rec.fs:g} Hz"),
        ("start", start),
        ("source", f"{os.path.basename(rec.source_path)} ({rec.source_format}, SHA-256 {rec.sha256[:12]})"),
        ("channels", ", ".join(f"{c.name} [{c.unit or '-'}, axis {c.axis or '-'}]" for c in rec.channels)),
    ]
    kv += [(METADATA_LABELS.get(k, k), str(v)) for k, v in r.metadata.items()]
    kv.append(("data quality", quality_text(r)))
    doc.add(table(["item", "value"], [(k, Paragraph(markup(v), st["cell"])) for k, v in kv], st,
                  col_widths=[40 * mm, TEXT_WIDTH - 40 * mm], numeric_from=99))  # fmt: skip
    stats = {c.name: time_stats(c.data, rec.fs, unit=c.unit).to_dict() for c in rec.channels[:4]}
    header = ["statistic", "unit", *[f"{n} ({stats[n].get('unit') or '-'})" for n in stats]]
    widths = [38 * mm, 18 * mm] + [(TEXT_WIDTH - 56 * mm) / max(len(stats), 1)] * len(stats)
    rows = [row for row in stats_table_rows(stats) if row[0] in RUN_PAGE_STATS]
    doc.add(
        spacer(2),
        KeepTogether(
            [
                doc.table_heading(f"Statistics of {markup(run_title(r.label))}", st),
                table(header, rows, st, col_widths=widths, numeric_from=2),
            ]
        ),
    )
    c = r.check
    if c is None:
        doc.add(spacer(2), Paragraph(markup(r.note), st["verdict_fail"]))
        return
    cmp = c.comparison
    d = MODEL_DIGITS
    rows = [
        [label, fmt(v["measured"]), fmt(v["simulated"], d), fmt(v["difference"], d)]
        for label, v in cmp.table().iterrows()
    ]
    rows.append(["RMS error, of measured (%)", "", "", fmt(c.rms_error_percent, d)])
    doc.add(spacer(2), KeepTogether([
        doc.table_heading(f"{markup(run_title(r.label))} against the model ({markup(cmp.simulated_source)}, "
                          f"{c.speed_m_s:g} m/s; means removed)", st),
        table(["parameter", f"measured ({SI_ACCELERATION})", f"model ({SI_ACCELERATION})",
               f"difference ({SI_ACCELERATION})"], rows, st, col_widths=[50 * mm] + [(TEXT_WIDTH - 50 * mm) / 3] * 3),
    ]))  # fmt: skip
    road = c.road
    doc.add(
        Paragraph(
            f"Road estimated from this run: G_q(n0) = {fmt(road.gq_n0_m3 * 1e6, d)}·10⁻⁶ m³, ISO 8608 class "
            f"{road.iso_class} (toolkit.roughness at {road.fs:g} Hz; internal sources add "
            f"{fmt(road.internal_sources_rms, d)} m/s² RMS). The model is simulated on that road (seed {c.seed}), so the "
            f"RMS agrees by construction up to the realisation's scatter (a few per cent, hence model numbers to "
            f"{d} significant digits); the largest octave-band difference, {fmt(c.worst_band_db, d)} dB, tests the "
            "spectrum's shape.",
            st["small"],
        )
    )
    doc.add(
        Paragraph(
            markup(f"Verdict: {verdict_headline(c.validation)}"),
            st["verdict_pass" if c.verdict == "pass" else "verdict_fail"],
        )
    )
    if r.unsafe:
        doc.add(Paragraph(markup(f"This verdict is unsafe: {r.unsafe}."), st["verdict_fail"]))
    from toolkit.validation import verdict_rows

    listed = " · ".join(f"{n} {v} ({t}) {res}" for n, v, t, res in verdict_rows(c.validation))
    doc.add(Paragraph(markup(f"Criteria (toolkit.validation): {listed}"), st["small"]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        meas = welch_psd(cmp.measured_signal, cmp.fs, resolution_hz=psd_resolution_hz, unit=SI_ACCELERATION)
        sim = welch_psd(cmp.simulated_signal, cmp.fs, resolution_hz=psd_resolution_hz, unit=SI_ACCELERATION)
    fig = figures.psd_overlay_figure(
        meas, sim, unit=SI_ACCELERATION, title=f"{run_title(r.label)}: PSD of {channel}"
    )
    fig.set_size_inches(
        figures.PAGE_WIDTH_IN, 1.6
    )  # one page a run with the data-quality row and an unsafe note
    doc.add_figure(f"psd_{r.name}", fig, f"Welch PSD of {markup(run_title(r.label))}, measured (solid) and model (dashed), "
                   f"{psd_resolution_hz:g} Hz bins, with confidence bands.", st)  # fmt: skip


def unsafe_runs(runs) -> list[str]:
    """Labels of the compared runs whose quality findings make their verdict unsafe (toolkit.quality)."""
    return [r.label for r in runs if r.check is not None and r.unsafe]


def unsafe_pool_note(runs) -> str:
    """'' or the sentence saying which pooled runs have a verdict the quality findings make unsafe."""
    bad = unsafe_runs(runs)
    if not bad:
        return ""
    return (f"UNSAFE: the pool holds {', '.join(bad)}, with clipping, dropouts or a non-stationary "
            "record (table 1)")  # fmt: skip


def _campaign_verdict_line(verdict, st, runs=()) -> Paragraph:
    """Line 1: the pooled verdict (toolkit.campaign_verdict) and whether unsafe runs are in it, or why there is none."""
    if verdict is None:
        return Paragraph(
            "Campaign verdict: none - no run could be compared with the model (see the table).",
            st["verdict_fail"],
        )
    unsafe = unsafe_pool_note(runs)
    return Paragraph(
        markup(verdict.summary()) + ". One test of the spectral shape over every compared run, each "
        "with its own fitted road level, speed and fs (toolkit.campaign_verdict; false-fail rate in "
        "docs/validation.md). " + markup(verdict.power_words) + (f" {markup(unsafe)}." if unsafe else ""),
        st["verdict_pass" if verdict.passed and not unsafe else "verdict_fail"],
    )


def run_road_class(r: RunRow) -> str | None:
    """A compared run's ISO 8608 class (``toolkit.run_context``): the metadata's ``road_class``, else the class of
    the G_q(n0) fitted from it; None outside A-H."""
    from toolkit.run_context import run_context

    ctx = run_context(r.metadata, recording=r.name, fitted_gq_n0_m3=None if r.metadata.get("road_class")
                      else r.check.road.gq_n0_m3)  # fmt: skip
    return ctx.road_class if ctx.road_class in ROAD_CLASSES else None


ROAD_CLASSES = tuple("ABCDEFGH")


def _model_curves(model, rows: list[RunRow]) -> list[tuple[np.ndarray, np.ndarray, str]]:
    """The model's exact expected RMS against speed, one curve per road class and sample rate of the compared
    runs (at the class's geometric-mean G_q(n0), ISO 8608, and the group's most common point): a day of
    class C and D runs at 1 and 2 kHz is drawn against four curves, never against a median of mixed classes."""
    from toolkit.model import parse_point
    from toolkit.run_context import run_context
    from toolkit.stationary import expected_rms

    checked = [r for r in rows if r.check is not None]
    groups: dict[tuple[str, float], list[RunRow]] = {}
    for r in checked:
        cls = run_road_class(r)
        if cls is not None:
            groups.setdefault((cls, float(r.check.road.fs)), []).append(r)
    speeds = [r.check.speed_m_s for r in checked]
    curves = []
    for (cls, fs), members in sorted(groups.items()):
        point = Counter(r.metadata["point"] for r in members).most_common(1)[0][0]
        xs = np.linspace(0.5 * min(speeds), 1.5 * max(speeds), 25)
        where = {"sensor": parse_point(point, "point")}
        road = run_context({"road_class": cls})
        ys = np.array([expected_rms(model, replace(road, speed_m_s=float(v)).excitation(), fs=fs, points=where)["sensor"]
                       for v in xs])  # fmt: skip
        curves.append((xs, ys, f"model, class {cls}, {fs:g} Hz, at {point}"))
    return curves


def build_campaign_report(
    store_path,
    *,
    model_path,
    out_path,
    channel: str = "Z",
    tolerance_percent: float | None = None,
    seed: int = 0,
    psd_resolution_hz: float = 0.5,
    progress=None,
    generated_at: datetime | None = None,
) -> CampaignReportSummary:
    """Check the inputs, compare every run with the model, lay out and write the PDF atomically."""
    from ingest import Store
    from toolkit.model import load_model
    from toolkit.validation import ValidationSpec

    if tolerance_percent is None:  # the one default of every verdict (docs/validation.md)
        tolerance_percent = ValidationSpec().rms_error_max_percent
    if not (
        isinstance(tolerance_percent, (int, float))
        and math.isfinite(tolerance_percent)
        and tolerance_percent > 0
    ):
        raise ReportError(f"tolerance_percent={tolerance_percent!r}: expected a positive percentage, e.g. 5")
    out = _check_out(out_path)
    store_path = os.fspath(store_path)
    if not os.path.exists(store_path):
        raise ReportError(f"{store_path}: no such campaign store")
    store = Store(store_path, create=False)
    infos = sorted(
        store.list_recordings(), key=lambda i: i.name
    )  # run01, run02, … whatever order they came in
    if not infos:
        raise ReportError(f"{store_path}: the store holds no recordings")
    model = load_model(model_path)
    names = [i.name for i in infos]
    labels = short_labels(names)
    runs, recs = [], []
    for k, (info, label) in enumerate(zip(infos, labels, strict=True), 1):
        rec, row = _run(store, info.name, label, info, model, channel, tolerance_percent, seed + k - 1)
        runs.append(row)
        recs.append(rec)
        if progress is not None:
            progress(k, len(infos), info.name)

    st = styles()
    campaign = Path(store_path).stem
    doc = ReportDocument(
        title=f"harvib day's report: {campaign}",
        footer=f"harvib {harvib.__version__} · day's report · {campaign} · model {model.name}",
    )
    when = (
        (generated_at or datetime.now(timezone.utc)).astimezone(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    )
    counts = Counter(r.verdict or "not compared" for r in runs)
    from toolkit.campaign_power import with_power
    from toolkit.campaign_verdict import pooled_verdict

    evidence = [r.evidence for r in runs if r.evidence is not None]
    verdict = with_power(pooled_verdict(evidence), model) if evidence else None
    doc.add(_campaign_verdict_line(verdict, st, runs))
    doc.add(
        Paragraph("Field-day report", st["title"]),
        Paragraph(
            markup(
                " · ".join(
                    [Path(store_path).name, *recording_days(infos), f"{len(runs)} runs, channel {channel}"]
                )
            ),
            st["subtitle"],
        ),
    )
    command = shlex.join(
        [
            "harvib",
            "report",
            store_path,
            "--campaign",
            "--model",
            os.fspath(model_path),
            "--channel",
            channel,
            "--tolerance",
            f"{tolerance_percent:g}",
            "--out",
            os.fspath(out),
        ]
    )
    kv = [
        ("store", store_path),
        ("model", f"{model.name} ({model.source_path}, SHA-256 {text_sha256(model.text)[:12]})"),
        ("verdicts", ", ".join(f"{v}: {n}" for v, n in sorted(counts.items()))),
        ("generated", f"{when}, harvib {harvib.__version__}"),
        ("command", command),
    ]
    shared = common_metadata(runs)
    if shared:
        kv.insert(1, ("every run", "; ".join(shared_text(k, v) for k, v in shared.items())))
    if labels != names:
        kv.insert(
            1, ("run labels", "the part of each recording name that differs (full names on each run's page)")
        )
    doc.add(table(["item", "value"], [(k, Paragraph(markup(v), st["cell"])) for k, v in kv], st,
                  col_widths=[32 * mm, TEXT_WIDTH - 32 * mm], numeric_from=99), spacer(3))  # fmt: skip
    doc.add(*_summary_table(doc, runs, st, channel))
    doc.add(
        Paragraph(
            f"Statistics of channel {markup(channel)} in m/s² over the whole record (toolkit.signals.time_stats; Pearson "
            f"kurtosis, normal = 3). Each run is compared with model {markup(model.name)} at its own measurement point "
            f"and forward speed from its metadata, on the road whose G_q(n0) explains its RMS (toolkit.run_check): "
            f"verdict PASS when every criterion of toolkit.validation that carries information passes (band RMS "
            f"ratios, PSD inside the measured confidence band, in the model's valid band); the RMS error (limit "
            f"{tolerance_percent:g} %) is fitted by the road level and shown, not counted. 'worst band' is the largest "
            f"octave-band RMS difference between model and run. One run has little power (docs/validation.md): the "
            f"campaign verdict on line 1 pools every run.",
            st["small"],
        )
    )
    for r in runs:
        if r.note:
            doc.add(Paragraph(markup(f"• {r.label}: {r.note}"), st["small"]))
    doc.add(
        Paragraph(
            "Quality: the findings of the data-quality screen (toolkit.quality, docs/quality.md; stored at ingest). "
            "A verdict marked (unsafe) rests on a run with clipping, dropouts or a non-stationary record.",
            st["small"],
        )
    )
    for r in runs:
        if r.unsafe and r.check is not None:
            doc.add(Paragraph(markup(f"• {r.label}: verdict unsafe: {r.unsafe}"), st["verdict_fail"]))
    for r, rec in zip(runs, recs, strict=True):
        _run_page(doc, r, rec, st, channel, psd_resolution_hz)

    doc.add(PageBreak(), Paragraph("RMS against forward speed", st["h1"]))
    with_speed = [r for r in runs if r.metadata.get("speed_m_s") is not None and math.isfinite(r.rms_m_s2)]
    if with_speed:
        fig = campaign_figures.rms_against_speed_figure(
            [float(r.metadata["speed_m_s"]) for r in with_speed], [r.rms_m_s2 for r in with_speed],
            [r.label for r in with_speed], [r.verdict for r in with_speed], channel=channel, unit=SI_ACCELERATION,
            title=f"RMS of {channel} against forward speed", model_curve=_model_curves(model, runs))  # fmt: skip
        doc.add_figure(
            "rms_speed",
            fig,
            f"RMS of {markup(channel)} of every run with a speed in its metadata, "
            "against that speed (marker: verdict); each line is the model's exact expected RMS on the road class "
            "(ISO 8608 geometric mean) and at the sample rate of the runs it is drawn for.",
            st,
        )
    else:
        doc.add(
            Paragraph(
                "No run has a forward speed in its metadata (harvib meta STORE REC --set speed_m_s=...).",
                st["body"],
            )
        )
    pdf = doc.render()
    pages = len(PdfReader(io.BytesIO(pdf)).pages)
    write_pdf(out, pdf)
    return CampaignReportSummary(path=os.fspath(out), pages=pages, channel=channel,
                                 tolerance_percent=float(tolerance_percent), runs=tuple(runs), campaign_verdict=verdict,
                                 figures=tuple(doc.captions), tables=tuple(doc.tables))  # fmt: skip
