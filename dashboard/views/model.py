"""Model vs measurement page: pick a model and an excitation, simulate, compare with a measured channel."""

from __future__ import annotations

import os
import tempfile
import warnings
from pathlib import Path

import pandas as pd
import streamlit as st

from dashboard import cache, choices, figures, safety, sidebar, state
from dashboard.session import session
from harvib.base.units import SI_ACCELERATION
from toolkit.defaults import ROAD_CLASS, SPEED_M_S
from toolkit.labels import labelled
from toolkit.validation import ValidationSpec, verdict_rows

TITLE = "Model vs measurement"
ROAD_CLASSES = list("ABCDEFGH")


def excitation_picker(key: str, *, allow_none: bool = True, context=None):
    """Road (ISO 8608 class, speed) / pulse / none; returns the toolkit excitation object.

    ``context`` (``toolkit.run_context.RunContext``) sets the road class and speed to the run's own
    each time another recording is picked; a value changed on the page is shown as an override."""
    from toolkit.excitation import NoExcitation, PulseExcitation, RoadExcitation

    kinds = ["road", "pulse"] + (["none"] if allow_none else [])
    kind = st.radio("Excitation", kinds, horizontal=True, key=f"{key}_excitation")
    if kind == "road":
        class_key, speed_key = f"{key}_road_class", f"{key}_speed"
        if context is not None and st.session_state.get(f"_{key}_context_of") != context.recording:
            st.session_state[f"_{key}_context_of"] = context.recording  # a new run: its own class and speed
            st.session_state[class_key] = context.road_class or ROAD_CLASS
            st.session_state[speed_key] = float(context.speed_m_s or SPEED_M_S)
        c1, c2 = st.columns(2)
        road_class = c1.selectbox(
            "ISO 8608 road class",
            ROAD_CLASSES,
            key=class_key,
            **({} if class_key in st.session_state else {"index": ROAD_CLASSES.index(ROAD_CLASS)}),
        )
        speed = c2.number_input(
            "Speed (m/s)",
            min_value=0.01,
            step=0.05,
            key=speed_key,
            **({} if speed_key in st.session_state else {"value": SPEED_M_S}),
        )
        if context is not None:
            from toolkit.run_context import run_context

            shown = run_context(
                {
                    "speed_m_s": context.speed_m_s,
                    "road_class": context.road_class if context.sources.get("road") == "metadata" else None,
                },
                recording=context.recording,
                speed_m_s=float(speed),
                road_class=road_class,
            )
            st.caption(_context_caption(context, shown))
        return RoadExcitation(road_class=road_class, speed_m_s=float(speed))
    if kind == "pulse":
        return PulseExcitation()
    return NoExcitation()


def _context_caption(stored, shown) -> str:
    """Where the road class and speed come from: the run's metadata, a default, or an override on the page."""
    from toolkit.run_context import how_to_set

    parts = [f"Run {stored.recording!r}: " if stored.recording else "No recording: "]
    said = []
    if stored.speed_m_s is None:
        said.append(
            f"no speed in its metadata (set it with `{how_to_set('speed_m_s', recording=stored.recording)}`)"
        )
    if stored.sources.get("road") != "metadata":
        said.append(
            f"no road class in its metadata, class {ROAD_CLASS} is the default "
            f"(set it with `{how_to_set('road_class', recording=stored.recording)}`)"
        )
    if not said:
        said.append(f"speed {stored.speed_m_s:g} m/s and road class {stored.road_class} from its metadata")
    overrides = [f"**override**: {n}" for n in shown.overrides]
    return parts[0] + "; ".join(said + overrides) + "."


POINT_TARGET = "measurement point"
CHANNELS_KEY = "model_channels"  # the channels judged together (each its own verdict, and a joint one)


def _point_text(point: tuple[str, float, float] | None) -> str | None:
    return f"{point[0]}:{point[1]:g}:{point[2]:g}" if point else None


def _run_context(store: str | None, name: str | None, rec):
    """The picked run's context (``toolkit.run_context``: its metadata's point, speed, road class; its fs)."""
    from toolkit.run_context import run_context

    row = (
        next((r for r in cache.list_recordings(store) if r["name"] == name), None) if store and name else None
    )
    return run_context((row or {}).get("metadata"), recording=name, fs_hz=rec.fs if rec is not None else None)


def _stored_point(store: str | None, name: str | None) -> tuple[str, float, float] | None:
    """The recording's measurement point from its metadata (``harvib meta … --set point=…``), if it has one."""
    if not store or not name:
        return None
    from toolkit.model import parse_point

    point = _run_context(store, name, None).point
    return parse_point(point, f"recording {name!r} point") if point else None


def _point_inputs(store, name, target: str, col_long, col_lat) -> tuple[str, float, float] | None:
    """Body and offsets of the compared point: the recording's stored point, as editable defaults; None
    (and a message saying how to set it) when the recording has none and none is typed in."""
    stored = _stored_point(store, name)
    if st.session_state.get("_model_point_of") != (store, name):  # a new recording: show its own point
        st.session_state["_model_point_of"] = (store, name)
        st.session_state["model_long"] = stored[1] if stored else None
        st.session_state["model_lat"] = stored[2] if stored else None
    body = stored[0] if stored else "frame"
    off = target != POINT_TARGET
    longitudinal = col_long.number_input(
        "Sensor longitudinal offset (m)", key="model_long", disabled=off, placeholder="not stored"
    )
    lateral = col_lat.number_input(
        "Sensor lateral offset (m)", key="model_lat", disabled=off, placeholder="not stored"
    )
    if off:
        return None
    col_long.caption(
        safety.plain(f"on body {body!r}" + (" (the recording's stored point)" if stored else ""))
    )
    if longitudinal is None or lateral is None:
        from toolkit.run_context import how_to_set

        if name is None:
            st.info(
                "Type the sensor offsets of the point to simulate (a recording's stored point fills them in)."
            )
        else:
            st.warning(
                safety.plain(
                    f"Recording {name!r} has no measurement point in its metadata: type the sensor "
                    f"offsets, or set it on the Recordings page or with {how_to_set('point')}."
                )
            )
        return None
    return body, float(longitudinal), float(lateral)


def render() -> None:
    st.title(TITLE)
    model = sidebar.model()
    if model is None:
        return
    st.caption(
        safety.plain(
            f"{model.name}: {len(model.bodies)} bodies, {len(model.dofs)} DOF, "
            f"{len(model.connections)} connections, {len(model.sources)} internal sources — "
            f"{model.source_path}"
        )
    )
    with st.expander("Modes of the model"), state.shown_errors("modes"):
        modal = cache.modal(model.sha256, model)
        st.dataframe(modal.modes, width="stretch")
        for rb in modal.rigid_body_modes:
            st.info(f"Rigid-body mode: {rb['description']}")

    store = state.allowed_store()
    rec = None
    name = None
    if store and os.path.exists(store):
        with state.shown_errors("store"):
            picked = state.select_recording(store)
            if picked:
                name, rec = picked
    exc = None
    with state.shown_errors("excitation"):
        exc = excitation_picker("model", context=_run_context(store, name, rec))
    c1, c2, c3, c4 = st.columns(4)
    default_fs = float(rec.fs) if rec is not None else 200.0
    default_duration = float(min(rec.duration_s, 60.0)) if rec is not None else 30.0
    duration = c1.number_input(
        "Duration (s)", min_value=1.0, max_value=600.0, value=default_duration, key="model_duration"
    )
    fs = c2.number_input(
        "Sample rate (Hz)", min_value=10.0, max_value=5000.0, value=default_fs, key="model_fs"
    )
    seed = c3.number_input("Seed", min_value=0, value=0, step=1, key="model_seed")
    internal = c4.checkbox("Internal sources", value=True, key="model_internal")
    d1, d2, d3, d4 = st.columns(4)
    channel = None
    if rec is not None:
        with d1:
            channel = state.select_channel(
                rec, label="Measured channel (shown in detail)", key="model_channel"
            )
    target = d2.selectbox("Simulated quantity", [POINT_TARGET, *model.dofs], key="model_target")
    point = _point_inputs(store, name, target, d3, d4)
    judged = _channels_picker(store, name, rec, channel)
    tolerance = st.slider(
        "RMS-error limit (%) of the verdict",
        1.0,
        50.0,
        float(ValidationSpec().rms_error_max_percent),
        1.0,
        key="model_tolerance",
    )
    # Remembered for the Report page (widget values are dropped when the page changes).
    session.simulated_dof = (
        target if target != POINT_TARGET else (f"{point[0]}:{point[1]:g}:{point[2]:g}" if point else "")
    )
    session.tolerance_pct = float(tolerance)

    if exc is not None and st.button("Simulate", type="primary", key="model_run"):
        bar = st.progress(0.0, text="Simulating…")
        with state.shown_errors("simulation"):
            key = cache.simulation_key(
                model, exc, duration_s=float(duration), fs=float(fs), seed=int(seed), internal=bool(internal)
            )
            result = cache.simulation(key, model, exc)
            session.simulation = result
        bar.progress(1.0, text="Simulation done")

    result = session.simulation
    if result is None:
        st.info("Set the model and excitation, then press Simulate.")
        return
    st.subheader("Simulated RMS acceleration")
    st.dataframe(dof_rms_table(result), width="stretch")
    _save_controls(result, store)
    if target == POINT_TARGET and point is None:
        return
    if rec is None or channel is None:
        from toolkit.compare_workflow import Target, simulated_at

        label = target if target != POINT_TARGET else f"{point[0]} point ({point[1]:g}, {point[2]:g}) m"
        one = (
            Target(kind="dof", value=target)
            if target != POINT_TARGET
            else Target(kind="point", value=_point_text(point))
        )
        st.plotly_chart(
            figures.overlay_figure(
                {f"simulated {label}": (result.t, simulated_at(result, one))}, unit=SI_ACCELERATION
            ),
            width="stretch",
            key="model_overlay_sim",
        )
        st.info("Open a store with a recording to compare the simulation with a measured channel.")
        return
    t0, t1 = state.selected_window(store, name, rec.duration_s)
    if not st.checkbox(
        f"Measured: only the window chosen on the Recordings page ({t0:.2f}–{t1:.2f} s)",
        value=True,
        key="model_use_window",
    ):
        t0, t1 = 0.0, rec.duration_s
    chosen = list(dict.fromkeys([channel, *judged]))
    with state.shown_errors("comparison"):
        targets = _targets(store, name, rec, chosen, target, point)
        if targets is None:
            return
        _comparison(store, name, rec, chosen, channel, (t0, t1), result, targets, tolerance)


def dof_rms_table(result) -> pd.DataFrame:
    """RMS acceleration per DOF with its unit (m/s² for heave, rad/s² for pitch and roll), one row per DOF."""
    rms = result.rms_acceleration
    return pd.DataFrame(
        {"unit": [result.model.acceleration_unit(d) for d in rms.index], "RMS acceleration": rms.to_numpy()},
        index=pd.Index(rms.index, name="DOF"),
    )


def _zoom_window(sig, key: str) -> tuple[float, float]:
    """The zoom of the overlay: a slider over the common time base, 2 s around the largest measured peak by default."""
    t = sig.index.to_numpy()
    duration = float(t[-1]) if t.size else 0.0
    default = figures.largest_peak_window(t, sig.iloc[:, 0].to_numpy())
    lo, hi = choices.kept(
        st.slider,
        "Zoom (s) of the overlay's lower panel",
        0.0,
        max(duration, 0.01),
        key=key,
        default=default,
        step=0.01,
        format="%.2f",
    )
    if not (0 <= lo < hi <= duration + 1e-9):
        lo, hi = default
    return lo, hi


def _run_metadata(store: str | None, name: str | None):
    row = (
        next((r for r in cache.list_recordings(store) if r["name"] == name), None) if store and name else None
    )
    return (row or {}).get("metadata")


def _channels_picker(store, name, rec, channel) -> list[str]:
    """The channels judged together: default every channel with its own ``point.<channel>``, else the one
    shown in detail (``toolkit.compare_workflow.channels_with_points``)."""
    if rec is None:
        return []
    from toolkit.compare_workflow import channels_with_points

    names = list(rec.channel_names)
    default = channels_with_points(_run_metadata(store, name), rec) or [channel]
    untouched = st.session_state.get(CHANNELS_KEY) == st.session_state.get("_model_channels_default")
    if st.session_state.get("_model_channels_of") != (store, name) or untouched:  # a new recording or detail
        st.session_state["_model_channels_of"] = (
            store,
            name,
        )  # channel: its own default, unless the user chose
        st.session_state[CHANNELS_KEY] = st.session_state["_model_channels_default"] = default
    picked = st.multiselect(
        "Channels judged (a verdict each, and a joint one)",
        names,
        key=CHANNELS_KEY,
        help="Each channel is compared at its own point (harvib meta … --set point.CH=BODY:LONG:LAT), "
        "else at the point above.",
    )
    return [c for c in names if c in picked]


def _targets(store, name, rec, chosen, target, point):
    """Each channel's target (``toolkit.compare_workflow.channel_targets``): the DOF, else the channel's own point,
    else the point in the fields above; None (said on the page) when a channel has neither."""
    from toolkit.compare_workflow import channel_targets, own_points

    meta = _run_metadata(store, name)
    if target != POINT_TARGET:
        return channel_targets(meta, chosen, recording=name, dof=target)
    own = own_points(meta, rec)
    if point is None and any(c not in own for c in chosen):
        return None  # _point_inputs said how to set the point
    return channel_targets(
        meta, chosen, recording=name, store=store, own=own, default_point=_point_text(point)
    )


def _comparison(store, name, rec, chosen, channel, window_s, result, targets, tolerance) -> None:
    """Every chosen channel judged by the one workflow; the per-channel and joint verdicts, then the detail of
    ``channel`` (overlay, Table 6, verdict, PSD, band ratios)."""
    from toolkit.timeseries import Signal

    # The model computes m/s²: Signal.in_si converts a channel in g or mm/s² (the one rule, harvib.base.units).
    signals = [
        Signal.from_channel(rec.channel(c), fs_hz=rec.fs, where=f"{store}: recording {name!r}")
        .in_si()
        .window(*window_s)
        for c in chosen
    ]
    for note in dict.fromkeys(s.unit_note for s in signals if s.unit_note):
        st.caption(note)
    measured_key = (store, cache.mtime(store), name, tuple(chosen), *window_s)
    targets_key = tuple((c, t.kind, t.value) for c, t in targets.items())
    with st.spinner("Comparing, and the power of each verdict…"):
        result_all = cache.model_comparison(
            cache.result_key(result),
            measured_key,
            targets_key,
            float(tolerance),
            name,
            result,
            signals,
            targets,
        )
    if len(result_all.channels) > 1:
        st.subheader(f"Verdicts of {len(result_all.channels)} channels")
        st.dataframe(result_all.table(), width="stretch", key="model_channel_verdicts")
        joint = result_all.joint
        (st.success if joint.passed else st.warning)(f"Joint verdict: {joint.summary()}")
        st.caption(
            f"Joint rule: {joint.rule}; Šidák's per-channel level for {joint.alpha:g} over "
            f"{len(joint.channels)} channels: {joint.per_channel_level:.3g}."
        )
    one = result_all.channel(channel)
    cmp, verdict, unit = one.comparison, one.verdict, SI_ACCELERATION
    st.subheader(safety.plain(f"{channel} against {one.target.describe()}"))
    with warnings.catch_warnings():
        warnings.simplefilter(
            "ignore"
        )  # a short record clamps the resolution; the figures state what was used
        spectra_df, ratio = cmp.spectra(), cmp.by_band()
    sig = cmp.signals()
    # one zoom per comparison: a new window or channel starts at its own largest peak
    zoom = _zoom_window(sig, f"model_zoom::{abs(hash((measured_key, channel, targets_key))) % 10**8}")
    st.plotly_chart(
        figures.overlay_figure(
            {c: (sig.index.to_numpy(), sig[c].to_numpy()) for c in sig.columns},
            unit=unit,
            title=f"Measured vs simulated at {cmp.fs:g} Hz (common time base)",
            zoom=zoom,
        ),
        width="stretch",
        key="model_overlay",
    )
    st.subheader("Table 6: measured vs simulated")
    c1, c2, c3 = st.columns(3)
    c1.metric("RMS measured", f"{cmp.measured.rms:.4g} {unit}")
    c2.metric("RMS simulated", f"{cmp.simulated.rms:.4g} {unit}")
    c3.metric("RMS error", f"{cmp.rms_error_percent:.2f} %")
    st.dataframe(labelled(cmp.table(), unit), width="stretch")
    # The one validation rule (toolkit.validation), as in harvib compare and the report.
    (st.success if verdict.passed else st.warning)(f"Model validation: {verdict.summary()}")
    band = verdict.information["valid_band_hz"]
    st.caption(
        f"Every criterion is judged in the model's valid band {band[0]:g}–{band[1]:g} Hz; the paper's "
        f"total-RMS error {verdict.information['total_rms_error_percent']:.2f} % is information. "
        + verdict.information["power_words"]
    )
    st.dataframe(
        pd.DataFrame(verdict_rows(verdict), columns=["criterion", "value", "threshold", "result"]),
        width="stretch",
        hide_index=True,
    )
    st.caption(
        f"Coherence is information only (at most {verdict.information['coherence_max']:.2f}): an "
        "independent road realisation has none even for a right model."
    )
    st.caption(
        f"Both signals at {cmp.fs:g} Hz over {cmp.duration_s:.2f} s; the error is relative to the "
        f"measured RMS ({cmp.rms_error_percent_of_simulated:.2f} % relative to the simulated one)."
    )
    st.download_button(
        "Download comparison (JSON)",
        _json(result_all.to_dict() if len(result_all.channels) > 1 else cmp.to_dict()),
        file_name="comparison.json",
        mime="application/json",
        key="model_cmp_json",
    )
    st.plotly_chart(figures.spectra_overlay_figure(spectra_df, unit=unit), width="stretch", key="model_psd")
    st.plotly_chart(figures.ratio_figure(ratio, column="rms_ratio"), width="stretch", key="model_ratio")
    st.dataframe(labelled(ratio, unit), width="stretch")


def _json(payload: dict) -> bytes:
    import json

    from harvib.base.jsonable import jsonable

    return json.dumps(jsonable(payload), indent=2).encode()


def _save_controls(result, store: str | None) -> None:
    from toolkit.simulate import save_simulation

    with st.expander("Save or download this simulation"):
        typed = st.text_input(
            "Run name", value=f"{result.excitation.kind}_seed{result.seed}", key="model_run_name"
        )
        run_name = safety.safe_name(typed)  # a name, never a path: separators and '..' become '_'
        if run_name != typed:
            st.caption(safety.plain(f"Saved and downloaded as {run_name!r}."))
        c1, c2 = st.columns(2)
        if store and c1.button("Save to the open store", key="model_save"):
            with state.shown_errors("save"), safety.WRITE_LOCK:
                used = save_simulation(result, store, run_name)
                st.success(safety.plain(f"Saved as /simulations/{used} in {store}"))
        if c2.button("Prepare HDF5 download", key="model_prepare"):
            with state.shown_errors("download"), tempfile.TemporaryDirectory(prefix="harvib-sim-") as tmp_dir:
                tmp = Path(tmp_dir) / f"{run_name}.h5"
                save_simulation(result, tmp, run_name)
                st.session_state["_sim_download"] = (tmp.name, tmp.read_bytes())
        if "_sim_download" in st.session_state:
            fname, data = st.session_state["_sim_download"]
            st.download_button(
                "Download simulation (HDF5)",
                data,
                file_name=fname,
                mime="application/x-hdf5",
                key="model_download",
            )
