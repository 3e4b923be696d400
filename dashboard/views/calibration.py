"""Calibration page: fit stiffness/damping to the recordings' spectra, or open a saved result.

Runs ``toolkit.calibrate`` on chosen recordings (point and speed from the form where the store
has no metadata) or shows a CAL.json written by ``harvib calibrate --out/--save``: parameter
table with 95 % intervals and identifiability, road roughness, correlation, before/after and the
PSD figure; the updated model file can be downloaded.
"""

from __future__ import annotations

import json

import pandas as pd
import streamlit as st

from dashboard import cache, choices, sidebar, state
from dashboard.figures_calibration import calibration_psd_figure
from dashboard.safety import plain
from toolkit.defaults import SPEED_M_S

TITLE = "Calibration"
RESULT_KEY = "cal_result"
CHANNELS_KEY = "cal_channels"


def parse_ranges(text: str) -> list:
    """One ``NAME=LOW:HIGH[:log]`` per line or comma-separated (``toolkit.calibrate.parse_range``)."""
    from toolkit.calibrate import CalibrationError, parse_range

    items = [p.strip() for line in text.splitlines() for p in line.split(",") if p.strip()]
    if not items:
        raise CalibrationError("parameters: expected at least one NAME=LOW:HIGH[:log], e.g. k4=1000:8000:log")
    return [parse_range(p) for p in items]


def _run_form(store: str) -> None:
    from toolkit import calibrate
    from toolkit.calibrate_check import with_verdicts
    from toolkit.calibrate_inputs import series_from_store, spectra_from_store
    from toolkit.model_update import updated_model_text

    model = sidebar.model()
    if model is None:
        return
    rows = {r["name"]: r for r in cache.list_recordings(store)}
    names = list(rows)
    if not names:
        st.warning(plain(f"{store}: the store holds no recordings yet."))
        return
    recs = st.multiselect("Recordings", names, default=names[:1], key="cal_recordings")
    picked = _channel_picker([rows[n] for n in recs])
    c2, c3, c4 = st.columns(3)
    point = c2.text_input("Point BODY:LONG:LAT (if not in metadata)", value="frame:3.5:0", key="cal_point")
    speed = c3.number_input(
        "Speed (m/s, if not in metadata)", min_value=0.01, value=SPEED_M_S, key="cal_speed"
    )
    band = c4.text_input("Band FMIN:FMAX (Hz)", value="0.5:25", key="cal_band")
    ranges_text = st.text_area(
        "Parameters and ranges (NAME=LOW:HIGH[:log], one per line)",
        value="ka1=300000:2000000:log\nca1=1000:12000:log\nk4=1000:8000:log",
        key="cal_ranges",
    )
    d1, d2 = st.columns(2)
    road = d1.radio("Road roughness G_q(n0)", ["per_run", "shared"], horizontal=True, key="cal_road")
    resolution = d2.number_input("Welch resolution (Hz)", min_value=0.02, value=0.1, key="cal_resolution")
    if not st.button("Run calibration", type="primary", key="cal_run"):
        return
    with state.shown_errors("calibration"):
        try:
            lo, hi = (float(x) for x in band.split(":"))
        except ValueError:
            raise calibrate.CalibrationError(
                f"band {band!r}: expected FMIN:FMAX in Hz, e.g. 0.5:25"
            ) from None
        ranges = parse_ranges(ranges_text)
        calibrate.check_ranges(model, ranges)
        if not recs:
            raise calibrate.CalibrationError("recordings: choose at least one")
        if not picked:
            raise calibrate.CalibrationError("channels: choose at least one")
        channel = picked[0]
        status = st.status("Calibrating…", expanded=False)
        if len(picked) > 1:
            result = _joint(
                model, store, recs, picked, point, speed, (lo, hi), resolution, ranges, road, status
            )
        else:
            spectra = spectra_from_store(
                store,
                recs,
                model,
                channel=channel,
                point=point or None,
                speed_m_s=speed,
                band=(lo, hi),
                resolution_hz=resolution,
            )
            result = calibrate.calibrate(model, spectra, ranges, road=road, progress=status.write)
            result = with_verdicts(
                result, series_from_store(store, recs, channel=channel), progress=status.write
            )
        status.update(label=f"Done in {result.objective['elapsed_s']:.1f} s", state="complete")
        payload = result.to_json(curves=True)
        payload["updated_model_text"] = updated_model_text(result)
        st.session_state[RESULT_KEY] = payload


def _channel_picker(rows: list[dict]) -> list[str]:
    """The channels to calibrate, among those of the chosen recordings (by name): one is ``toolkit.calibrate``,
    several are calibrated jointly (``toolkit.calibrate_joint``); the vertical channel (name or axis Z) by default."""
    options = list(dict.fromkeys(c for r in rows for c in r.get("channels", [])))
    vertical = [
        lab["name"]
        for r in rows[:1]
        for lab in r.get("channel_labels", [])
        if "Z" in (lab.get("name"), lab.get("axis"))
    ]
    choices.restore(CHANNELS_KEY, options, vertical[:1] or options[:1], multi=True)
    picked = st.multiselect(
        "Channels (several: joint calibration, each at its point.<channel>)",
        options,
        key=CHANNELS_KEY,
        help="Several channels are calibrated jointly by the vector Whittle "
        "likelihood, each at its point.<channel>, else the recording's "
        "point (docs/test_plan.md)",
    )
    choices.remember(CHANNELS_KEY, options)
    return list(picked)


def _joint(model, store, recs, channels, point, speed, band, resolution, ranges, road, status):
    """Joint calibration of several channels (``toolkit.calibrate_joint``), road level per recording, with each
    channel's verdict before and after (``toolkit.calibrate_check.with_verdicts``, as ``compare`` judges it)."""
    from toolkit.calibrate import CalibrationError
    from toolkit.calibrate_check import with_verdicts
    from toolkit.calibrate_inputs import joint_series_from_store
    from toolkit.calibrate_joint import calibrate_joint
    from toolkit.channel_points import csd_from_store

    if road != "per_run":
        raise CalibrationError("several channels: the road roughness is one per recording (per_run)")
    runs = csd_from_store(
        store,
        recs,
        model,
        channels=channels,
        point=point or None,
        speed_m_s=speed,
        band=band,
        resolution_hz=resolution,
    )
    result = calibrate_joint(model, runs, ranges, progress=status.write)
    return with_verdicts(result, joint_series_from_store(store, runs), progress=status.write)


def _open_saved() -> None:
    up = st.file_uploader(
        "…or open a result (CAL.json from harvib calibrate --out/--save)", type=["json"], key="cal_upload"
    )
    if up is not None:
        with state.shown_errors(up.name):
            data = json.loads(up.getvalue().decode("utf-8"))
            missing = [k for k in ("parameters", "correlation", "before", "after", "curves") if k not in data]
            if missing:
                st.error(
                    plain(f"{up.name}: keys {missing} missing; expected a file written by harvib calibrate")
                )
                return
            st.session_state[RESULT_KEY] = data


def _show(res: dict) -> None:
    from toolkit.calibrate_check import NO_VERDICT, NO_VERDICT_REASON

    st.subheader("Parameters")
    rows = pd.DataFrame(
        {
            n: {
                "before": _sig(p.get("initial")),
                "estimate": _sig(p["value"]),
                "95 % interval low": _sig(p["ci95"][0]),
                "95 % interval high": _sig(p["ci95"][1]),
                "identifiable": "yes" if p["identifiable"] else "no",
                "interval": p.get("interval_method", ""),
                "why not": p.get("reason", ""),
            }
            for n, p in res["parameters"].items()
        }
    ).T
    rows.index.name = "parameter"
    st.dataframe(rows, width="stretch")
    st.caption(plain(_summary(res)))
    c = res["correlation"]
    st.caption("Correlation of the estimates")
    st.dataframe(pd.DataFrame(c["matrix"], index=c["names"], columns=c["names"]).round(3))
    fits = pd.DataFrame(
        {
            n: {
                "verdict before": b.get("verdict", NO_VERDICT),
                "verdict after": res["after"][n].get("verdict", NO_VERDICT),
                "fails before": _failed(b),
                "fails after": _failed(res["after"][n]),
                "G_q(n0) (1e-6 m³)": _sig(1e6 * b["gq_n0_m3"]),
                "measured RMS (m/s²)": _sig(b["rms_measured_m_s2"]),
                "band RMS error before (%)": _sig(b["rms_error_pct"], 3),
                "band RMS error after (%)": _sig(res["after"][n]["rms_error_pct"], 3),
                "deviance per bin before": _sig(b["deviance_per_bin"], 3),
                "deviance per bin after": _sig(res["after"][n]["deviance_per_bin"], 3),
            }
            for n, b in res["before"].items()
        }
    ).T
    fits.index.name = "recording"
    st.subheader("Before and after")
    st.dataframe(fits, width="stretch")
    st.caption(
        "Verdict: toolkit.validation, as the Model vs measurement page and the reports use it, on the model simulated "
        + (
            "at each channel's point on the road fitted to its RMS"
            if res.get("joint")
            else "on the road fitted to the run's RMS"
        )
        + " (the same road before and after). "
        + _evidence_note(res)
        + (
            f" '{NO_VERDICT}' in the verdict column: {NO_VERDICT_REASON}"
            if NO_VERDICT in {*fits["verdict before"], *fits["verdict after"]}
            else ""
        )
    )
    obj = res["objective"]
    st.caption(
        plain(
            f"{obj.get('estimator', '')}; {obj.get('evaluations', '?')} evaluations; road G_q(n0) "
            f"{res['road_gq'].get('mode', '')}; bin redundancy {obj.get('bin_redundancy', float('nan')):.3g}."
        )
    )
    for i, (name, curve) in enumerate(res["curves"].items()):
        st.plotly_chart(calibration_psd_figure(curve, title=name), width="stretch", key=f"cal_psd_{i}")
    if res.get("updated_model_text"):
        st.download_button(
            "Download the updated model (TOML)",
            res["updated_model_text"],
            file_name="calibrated.toml",
            key="cal_download",
        )


def _summary(res: dict) -> str:
    """One sentence of the estimates (the table is drawn on a canvas; this is its text), naming a joint fit's channels."""
    parts = [
        f"{n} {_sig(p['value']):g} (95 %: {_sig(p['ci95'][0]):g} to {_sig(p['ci95'][1]):g}, "
        f"{'identifiable' if p['identifiable'] else 'not identifiable'})"
        for n, p in res["parameters"].items()
    ]
    if res.get("joint"):
        chans = [
            f"{r['name']}/{c} at {p}"
            for r in res.get("recordings", [])
            for c, p in zip(r.get("channels", []), r.get("points", []), strict=False)
        ]
        return f"Joint calibration of {len(chans)} channels ({', '.join(chans)}): " + "; ".join(parts) + "."
    return "Estimates: " + "; ".join(parts) + "."


def _sig(value, digits: int = 4):
    """``value`` rounded to ``digits`` significant digits for a table (None stays None)."""
    return None if value is None else float(f"{float(value):.{digits}g}")


def _evidence_note(res: dict) -> str:
    """Which criteria carried information in the before/after verdicts, and which were fitted (not counted)."""
    crit = [c for fit in res["before"].values() for c in fit.get("validation", {}).get("criteria", [])]
    fitted = list(dict.fromkeys(c["name"].split(" (")[0] for c in crit if c.get("fitted")))
    carried = list(dict.fromkeys(c["name"].split(" (")[0] for c in crit if not c.get("fitted")))
    if not crit:
        return ""
    return (
        f"Fitted to the run, not counted: {', '.join(fitted) or 'none'}. "
        f"Criteria that carried information: {'; '.join(carried)}."
    )


def _failed(fit: dict) -> str:
    """The criteria a before/after fit fails, ``;``-separated (empty when it passes or was not checked)."""
    return "; ".join(fit.get("validation", {}).get("failed", []))


def render() -> None:
    st.title(TITLE)
    st.caption(
        "Fit connection stiffness/damping to the measured PSDs (Whittle likelihood, road roughness as a "
        "nuisance parameter); 95 % intervals and identifiability for every parameter."
    )
    store = state.open_store()
    if store is not None:
        _run_form(store)
    _open_saved()
    res = st.session_state.get(RESULT_KEY)
    if res is None:
        st.info("Choose recordings and parameters, then press Run calibration (or open a saved result).")
        return
    _show(res)
