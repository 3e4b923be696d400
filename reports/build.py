"""``build_report``: one call from a campaign store (plus a simulation and a BO run) to a printable PDF."""

from __future__ import annotations

import io
import math
import os
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from pypdf import PdfReader

from harvib.base.errors import HarvibWarning
from reports import (
    section_appendix,
    section_calibration,
    section_comfort,
    section_contributions,
    sections,
)
from reports.inputs import load_inputs
from reports.pdf import ReportDocument, ReportError, styles, write_pdf

__all__ = ["ReportSummary", "build_report"]


@dataclass(frozen=True, kw_only=True)
class ReportSummary:
    """What a report holds: its file, page count, figure captions, verdict and the printed numbers (SI units)."""

    path: str
    pages: int
    recording: str
    channel: str
    sections: tuple[str, ...]
    figures: tuple[str, ...]
    tables: tuple[str, ...]
    measured: dict
    verdict: str | None = None  # "pass" / "fail" when a simulation was given (toolkit.validation)
    criteria: tuple[dict, ...] = ()  # the verdict's criteria: name, value, threshold, pass
    tolerance_percent: float | None = None
    rms_error_percent: float | None = None
    comparison: dict | None = None
    optimisation: dict | None = None
    sine_fit: dict | None = None
    channels: tuple[
        dict, ...
    ] = ()  # every channel with its own point: channel, target, pass, ... (2 or more)
    joint: dict | None = None  # their joint verdict (toolkit.compare_workflow.JointVerdict.to_dict)

    def to_dict(self) -> dict:
        return {
            "path": self.path, "pages": self.pages, "recording": self.recording, "channel": self.channel,
            "sections": list(self.sections), "figures": list(self.figures), "tables": list(self.tables),
            "verdict": self.verdict, "criteria": list(self.criteria),
            "tolerance_percent": self.tolerance_percent, "rms_error_percent": self.rms_error_percent,
            "measured": self.measured, "comparison": self.comparison, "optimisation": self.optimisation,
            "sine_fit": self.sine_fit, "channels": list(self.channels), "joint": self.joint,
        }  # fmt: skip


MEASUREMENT = "Measurement: statistics, time histories, spectra, spectrogram"
VALIDATION = "Model validation: Table 6, overlays, PSD, verdict (toolkit.validation criteria)"
EXCITATION = "Excitation fits: sine components, internal sources of the model"
OPTIMISATION = "Optimisation: parameters, RMS changes, convergence"


@dataclass(frozen=True)
class Section:
    """One numbered section of the report: its title, the input it is drawn from (None: the report has no such
    section), and ``draw(doc, styles, data, number)`` that lays it out."""

    title: str
    data: Any
    draw: Callable[[ReportDocument, dict, Any, int], None]


def _comparison(inp, spec) -> dict:
    """Table 6 numbers, band RMS ratios and the verdict with its power from the one measured-vs-model workflow
    (``toolkit.compare_workflow.compare_with_model``), the bands those of the verdict's spec. With the point
    from the metadata, every other channel with its own ``point.<channel>`` is judged too, and jointly."""
    from toolkit.compare_workflow import channel_targets, compare_with_model, own_points
    from toolkit.timeseries import Signal

    rec, where = inp.recording, f"{inp.store_path}: recording {inp.recording_name!r}"
    main = Signal.from_channel(inp.channel, fs_hz=rec.fs, where=where)
    own = own_points(inp.metadata, rec) if inp.simulated.target.source != "given" else {}
    others = [c for c in rec.channel_names if c in own and c != main.name]
    targets = {
        main.name: inp.simulated.target,
        **channel_targets(inp.metadata, others, recording=inp.recording_name, own=own),
    }
    with warnings.catch_warnings():
        warnings.simplefilter(
            "ignore", HarvibWarning
        )  # a short record clamps the resolution; the table says so
        result = compare_with_model(
            [main, *(Signal.of_recording(rec, c, where=where) for c in others)],
            targets,
            simulation=inp.simulation,
            spec=spec,
            measured_label=lambda s: f"measured {s.name}",
            simulated_label=lambda t: (
                f"simulated {inp.simulated.label if t is targets[main.name] else t.value}"
            ),
        )
    one = result.first
    out = one.comparison.to_dict()
    out["bands"] = one.bands.reset_index().to_dict(orient="records")
    cmp = one.comparison
    return {"table": cmp.table(), "rms_error_percent": float(cmp.rms_error_percent),
            "rms_error_percent_of_simulated": float(cmp.rms_error_percent_of_simulated), "dict": out,
            "bands": one.bands, "comparison": cmp, "verdict": one.verdict,
            "channels": result if len(result.channels) > 1 else None}  # fmt: skip


def build_report(
    store_path,
    recording: str,
    *,
    out_path,
    sim_path=None,
    sim_name: str | None = None,
    bo_path=None,
    bo_name: str | None = None,
    model_path=None,
    channel: str = "Z",
    dof=None,
    tolerance_percent: float | None = None,
    validation_spec=None,
    psd_resolution_hz: float = 0.5,
    spectrogram_resolution_hz: float = 1.0,
    sine_fit_max_s: float = 60.0,
    generated_at: datetime | None = None,
    calibration_path=None,
    simulation=None,
    optimization=None,
) -> ReportSummary:
    """Validate every input, compute the numbers, lay out and write the PDF atomically; return its summary.

    The simulation and the optimisation run come from files (``sim_path``, ``bo_path``) or in memory
    (``simulation``, ``optimization``: the toolkit's result objects, e.g. the dashboard's current runs).

    The verdict is toolkit.validation's (``validation_spec``, default thresholds in code);
    ``tolerance_percent`` overrides its RMS-error limit.
    """
    if tolerance_percent is not None and not (
        isinstance(tolerance_percent, (int, float))
        and math.isfinite(tolerance_percent)
        and tolerance_percent > 0
    ):
        raise ReportError(f"tolerance_percent {tolerance_percent!r}: expected a positive percentage, e.g. 5")
    out = Path(out_path)
    if out.suffix.lower() != ".pdf":
        raise ReportError(f"out_path {out}: expected a file name ending in .pdf")
    if out.is_dir():
        raise ReportError(f"out_path {out}: is a folder; expected a file name ending in .pdf")
    if not out.parent.exists():
        raise ReportError(f"out_path {out}: folder {out.parent} does not exist")
    inp = load_inputs(store_path, recording, channel=channel, sim_path=sim_path, sim_name=sim_name, dof=dof,
                      bo_path=bo_path, bo_name=bo_name, model_path=model_path, simulation=simulation,
                      optimization=optimization)  # fmt: skip

    # Numbers first: any error here happens before layout, and nothing is written.
    from toolkit.validation import ValidationSpec

    stats = sections.measured_stats(inp)
    spec = validation_spec or ValidationSpec()
    if tolerance_percent is not None:  # --tolerance overrides the spec's RMS-error limit
        spec = spec.with_overrides(rms_error_max_percent=float(tolerance_percent))
    comparison = _comparison(inp, spec) if inp.simulated is not None else None
    opt_numbers = sections.optimisation_numbers(inp.optimization) if inp.optimization is not None else None
    verdict = None
    if comparison is not None:
        verdict = "pass" if comparison["verdict"].passed else "fail"
        tolerance_percent = comparison["verdict"].spec.rms_error_max_percent

    fit = sections.measured_sine_fit(inp, sine_fit_max_s)
    calibration = section_calibration.load_calibration(calibration_path) if calibration_path else None
    comfort = section_comfort.comfort_numbers(inp)
    contributions = section_contributions.contributions_numbers(inp, dof or inp.stored_point or None)

    # The numbered sections, in order; one without its input (None) is left out and the others move up.
    plan = [section for section in (
        Section(MEASUREMENT, stats, lambda doc, st, data, n: sections.measurement_section(
            doc, inp, st, data, number=n, psd_resolution_hz=psd_resolution_hz,
            spectrogram_resolution_hz=spectrogram_resolution_hz)),
        Section(VALIDATION, comparison, lambda doc, st, data, n: sections.validation_section(
            doc, inp, st, data, number=n, verdict=verdict, tolerance_percent=tolerance_percent,
            psd_resolution_hz=psd_resolution_hz)),
        Section(EXCITATION, fit, lambda doc, st, data, n: sections.excitation_section(doc, inp, st, data, number=n)),
        Section(OPTIMISATION, opt_numbers,
                lambda doc, st, data, n: sections.optimisation_section(doc, inp, st, data, number=n)),
        Section(section_calibration.TITLE, calibration,
                lambda doc, st, data, n: section_calibration.calibration_section(doc, data, st, number=n)),
        Section(section_comfort.TITLE, comfort,
                lambda doc, st, data, n: section_comfort.comfort_section(doc, inp, st, data, number=n)),
        Section(section_contributions.TITLE, contributions, lambda doc, st, data, n:
                section_contributions.contributions_section(doc, inp, st, data, number=n)),
    ) if section.data is not None]  # fmt: skip
    titles = [f"{n}. {section.title}" for n, section in enumerate(plan, start=1)]
    titles += [section_appendix.TITLE] if inp.recording.warnings else []

    st = styles()
    doc = ReportDocument(
        title=f"harvib report: {inp.campaign} / {inp.recording_name}",
        footer=f"harvib {sections.harvib.__version__} · {inp.campaign} / {inp.recording_name} · "
               f"source SHA-256 {inp.recording.sha256[:12]}",
    )  # fmt: skip
    summary_head = {"verdict": verdict, "verdict_result": comparison["verdict"] if comparison else None,
                    "tolerance_percent": tolerance_percent, "sections": titles,
                    "rms_error_percent": comparison["rms_error_percent"] if comparison else None,
                    "key_numbers": sections.key_numbers(inp, stats, comparison, opt_numbers, tolerance_percent)}  # fmt: skip
    command = sections.command_line(inp, out_path=out_path, tolerance_percent=tolerance_percent, dof=dof,
                                    sim_name=sim_name, bo_name=bo_name, model_path=model_path)  # fmt: skip
    sections.title_section(doc, inp, st, summary=summary_head, command=command,
                           generated_at=generated_at or sections.now_utc())  # fmt: skip
    for n, section in enumerate(plan, start=1):
        section.draw(doc, st, section.data, n)
    section_appendix.appendix_section(doc, inp, st)

    pdf = doc.render()
    pages = len(PdfReader(io.BytesIO(pdf)).pages)
    write_pdf(out, pdf)
    return ReportSummary(
        path=os.fspath(out), pages=pages, recording=inp.recording_name, channel=inp.channel.name,
        sections=tuple(titles), figures=tuple(doc.captions), tables=tuple(doc.tables), measured=stats,
        verdict=verdict, sine_fit=fit.to_dict(),
        criteria=tuple(c.to_dict() for c in comparison["verdict"].criteria) if comparison else (),
        tolerance_percent=tolerance_percent if comparison is not None else None,
        rms_error_percent=comparison["rms_error_percent"] if comparison else None,
        comparison=comparison["dict"] if comparison else None, optimisation=opt_numbers,
        **_channel_summary(comparison["channels"] if comparison else None),
    )  # fmt: skip


def _channel_summary(result) -> dict:
    """``channels`` and ``joint`` of the summary: each channel's target and verdict, and the joint verdict."""
    if result is None:
        return {}
    return {
        "channels": tuple(
            {
                "channel": c.channel,
                "target": c.target.to_dict(),
                "pass": c.passed,
                "rms_error_percent": float(c.comparison.rms_error_percent),
                "false_fail_probability": c.false_fail_probability,
            }
            for c in result.channels
        ),
        "joint": result.joint.to_dict(),
    }
