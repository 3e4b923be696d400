"""Report section "Model calibration": ``harvib report ... --calibration CAL.json``.

CAL.json is what ``harvib calibrate --out UPDATED.toml`` writes next to the copy (or ``--save``):
the estimates with 95 % intervals and identifiability, the road roughness, the correlation
matrix, the before/after fits and, per recording, the measured PSD with its band and the model
PSD before and after (``toolkit.calibrate.CalibrationResult.to_json(curves=True)``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
from reportlab.lib.units import mm
from reportlab.platypus import KeepTogether, PageBreak, Paragraph

from reports.figures import BAND_FILL, MEASURED_STYLE, SIMULATED_STYLE, _figure, report_style
from reports.pdf import ReportDocument, ReportError, markup, spacer, table

TITLE = "Model calibration: fitted parameters, intervals, spectra before and after"
REQUIRED = ("parameters", "road_gq", "correlation", "before", "after", "objective", "curves")
PANELS_PER_FIGURE = 3
BEFORE_STYLE = {"color": "0.35", "linestyle": ":", "linewidth": 0.9}


def load_calibration(path) -> dict:
    """Read and check CAL.json; errors name the file and the missing key."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ReportError(f"--calibration {p}: cannot be read: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise ReportError(f"--calibration {p}: not JSON ({exc.msg}, line {exc.lineno})") from None
    if not isinstance(data, dict):
        raise ReportError(f"--calibration {p}: expected a JSON object written by harvib calibrate")
    for key in REQUIRED:
        if key not in data:
            raise ReportError(
                f"--calibration {p}: key {key!r} missing (write it with harvib calibrate --out or --save)"
            )
    data["_path"] = str(p)
    return data


def _f(v) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.4g}"


def calibration_figure(curves: dict, unit: str = "m/s²"):
    """Measured Welch PSD with its 95 % band, the model before (dotted) and after (dashed), per recording."""
    names = list(curves)
    with report_style():
        fig = _figure(1.9 * len(names) + 0.6)
        axes = np.atleast_1d(fig.subplots(len(names), 1, sharex=True))
        for ax, name in zip(axes, names, strict=True):
            c = curves[name]
            f = np.asarray(c["freq_hz"])
            ax.fill_between(f, c["lower"], c["upper"], label="measured 95 % band", **BAND_FILL)
            ax.plot(f, c["psd"], label="measured (Welch)", **MEASURED_STYLE)
            ax.plot(f, c["before"], label="model before", **BEFORE_STYLE)
            ax.plot(f, c["after"], label="model after", **SIMULATED_STYLE)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlim(f[0], f[-1])
            ax.set_ylabel(f"PSD (({unit})²/Hz)")
            ax.set_title(name)
        axes[-1].set_xlabel("frequency (Hz)")
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside upper center", ncol=4)
    return fig


def calibration_section(doc: ReportDocument, cal: dict, st, *, number: int) -> None:
    """Parameters table, fits before/after, correlation matrix, and the spectra figure."""
    from toolkit.calibrate_check import NO_VERDICT, NO_VERDICT_REASON

    body = st["body"]
    obj = cal["objective"]
    settings = cal.get("settings", {})
    doc.add(PageBreak(), Paragraph(f"{number}. Model calibration", st["h1"]))
    recs = (
        ", ".join(
            markup(r["name"] + (f" ({', '.join(r['points'])})" if r.get("points") else ""))
            for r in cal.get("recordings", [])
        )
        or "-"
    )  # a joint result: each recording's channel points
    road = cal["road_gq"]
    doc.add(
        Paragraph(
            f"From {markup(cal['_path'])}: model {markup(str(settings.get('model', '?')))} fitted to the PSDs of "
            f"{recs} in the band {markup(str(settings.get('band_hz', '?')))} Hz by the "
            f"{markup(obj.get('estimator', 'Whittle likelihood'))}, the road roughness G_q(n0) as a "
            f"{markup(str(road.get('mode', '?')).replace('_', ' '))} nuisance parameter; global search "
            f"{markup(obj.get('global', '?'))} then {markup(obj.get('local', '?'))}, {obj.get('evaluations', '?')} "
            f"evaluations. Intervals: Fisher information x bin redundancy {_f(obj.get('bin_redundancy'))} "
            + (
                "(road level and sensor noise per channel profiled out; profile likelihood where not quadratic). "
                if cal.get("joint")
                else "(profile likelihood where not quadratic). "
            )
            + "A parameter that is not identifiable keeps its value in the updated "
            f"model{': ' + markup(str(cal.get('updated_model'))) if cal.get('updated_model') else ''}.",
            body,
        )
    )
    rows = [
        [
            name,
            _f(p.get("initial")),
            _f(p["value"]),
            f"{_f(p['ci95'][0])} to {_f(p['ci95'][1])}",
            p.get("interval_method", "-"),
            "yes" if p["identifiable"] else "no",
        ]
        for name, p in cal["parameters"].items()
    ]
    doc.add(
        KeepTogether(
            [
                doc.table_heading("Calibrated parameters (SI units) with 95 % intervals", st),
                table(
                    ["parameter", "before", "estimate", "95 % interval", "interval", "identifiable"],
                    rows,
                    st,
                    numeric_from=1,
                ),
            ]
        )
    )
    rows, fails = [], []
    unjudged = any("verdict" not in f for f in (*cal["before"].values(), *cal["after"].values()))
    for name, b in cal["before"].items():
        a = cal["after"].get(name, {})
        rows.append(
            [
                name,
                _f(b["gq_n0_m3"] * 1e6),
                _f(b["rms_measured_m_s2"]),
                _f(b["rms_error_pct"]),
                _f(a.get("rms_error_pct")),
                _f(b["deviance_per_bin"]),
                _f(a.get("deviance_per_bin")),
                f"{b.get('verdict', NO_VERDICT)} / {a.get('verdict', NO_VERDICT)}",
            ]
        )
        fails += [f"{name} {when}: fails {'; '.join(f['validation']['failed'])}" for when, f in (("before", b), ("after", a))
                  if f.get("validation", {}).get("failed")]  # fmt: skip
    doc.add(
        KeepTogether(
            [
                doc.table_heading(
                    "Before and after: band RMS error of the model PSD, Whittle deviance per "
                    "bin (about 1 when the model explains the spectrum), and the verdict",
                    st,
                ),
                table(
                    [
                        "recording",
                        "G_q(n0) (1e-6 m³)",
                        "meas. RMS (m/s²)",
                        "band RMS error before (%)",
                        "after (%)",
                        "deviance per bin before",
                        "after",
                        "verdict before / after",
                    ],
                    rows,
                    st,
                    col_widths=[w * mm for w in (55, 16, 19, 17, 13, 18, 13, 23)],
                ),
            ]
        )
    )
    doc.add(
        Paragraph(
            markup(
                "The verdict is the validation rule of the report's comparison (toolkit.validation: RMS "
                "error, band RMS ratios, PSD inside the measured band), applied to the model simulated "
                "on the road fitted to "
                + ("each channel's RMS at the channel's own point" if cal.get("joint") else "each run's RMS")
                + ", the same road before and after."
                + (" " + ". ".join(fails) + "." if fails else "")
                + (f" '{NO_VERDICT}' in the verdict column: {NO_VERDICT_REASON}" if unjudged else "")
            ),
            st["small"],
        )
    )
    names = cal["correlation"]["names"]
    matrix = cal["correlation"]["matrix"]
    rows = [[n] + [_f(v) for v in row] for n, row in zip(names, matrix, strict=True)]
    doc.add(
        KeepTogether(
            [
                doc.table_heading("Correlation of the estimates (Fisher information)", st),
                table([""] + names, rows, st),
            ]
        )
    )
    doc.add(spacer(3))
    names = list(cal["curves"])
    for k in range(0, len(names), PANELS_PER_FIGURE):  # three recordings per figure fit a page
        part = {n: cal["curves"][n] for n in names[k : k + PANELS_PER_FIGURE]}
        doc.add_figure(
            f"calibration_psd_{k // PANELS_PER_FIGURE}",
            calibration_figure(part),
            "Measured Welch PSD (solid) with its 95 % chi-square band (grey), the model's expected Welch "
            "estimate before (dotted) and after calibration (dashed), each with its fitted road roughness.",
            st,
        )
