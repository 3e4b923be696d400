"""Optimisation page: choose parameters, ranges, weights and excitation; run BO live; maps, curves, download."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pandas as pd
import streamlit as st

from dashboard import figures_optimize as fig_mod
from dashboard import safety, sidebar, state
from dashboard.session import session
from dashboard.views.model import ROAD_CLASSES
from toolkit import optimize as opt
from toolkit.defaults import OBJECTIVE_WEIGHTS, ROAD_CLASS, SPEED_M_S

TITLE = "Optimisation"
PARTIAL_KEY = "opt_partial"
DEFAULT_WEIGHTS = ", ".join(f"{dof}={w:g}" for dof, w in OBJECTIVE_WEIGHTS.items())


def parse_space(text: str) -> list:
    """One ``NAME=LOW:HIGH[:log]`` per line (or comma-separated), parsed by ``toolkit.optimize``."""
    items = [p.strip() for line in text.splitlines() for p in line.split(",") if p.strip()]
    if not items:
        raise opt.OptimizeError("parameters: expected at least one NAME=LOW:HIGH, e.g. k4=2000:4000")
    return [opt.parse_param_spec(p) for p in items]


def _settings_form(model):
    c1, c2 = st.columns([3, 2])
    try:
        default_space = "\n".join(
            f"{r.name}={r.low:g}:{r.high:g}" + (":log" if r.scale == "log" else "")
            for r in opt.space_from_model(model)
        )
    except opt.OptimizeError:
        default_space = ""
    space_text = c1.text_area(
        "Parameters and ranges (NAME=LOW:HIGH[:log], one per line)",
        value=default_space,
        height=130,
        key="opt_space",
    )
    tunable = ", ".join(f"{p.name} ({p.unit.replace('*', '·')})" for p in model.parameters.values()) or "none"
    c1.caption(f"Model parameters: {tunable}")
    weights_text = c2.text_input(
        "Objective weights (DOF=WEIGHT; J = Σ w·rms, minimised)", value=DEFAULT_WEIGHTS, key="opt_weights"
    )
    kind = c2.radio("Excitation", ["pulse", "road"], horizontal=True, key="opt_excitation")
    road = None
    if kind == "road":
        r1, r2, r3 = c2.columns(3)
        road = {
            "kind": "road",
            "road_class": r1.selectbox(
                "Road class", ROAD_CLASSES, index=ROAD_CLASSES.index(ROAD_CLASS), key="opt_road_class"
            ),
            "speed_m_s": float(
                r2.number_input("Speed (m/s)", min_value=0.01, value=SPEED_M_S, key="opt_speed")
            ),
        }
        road_method = r3.selectbox(
            "Road RMS",
            ["expected", "simulated"],
            key="opt_road_method",
            help="expected: exact stationary RMS (fast, noise-free); simulated: road records",
        )
    else:
        road_method = "expected"
    d1, d2, d3, d4, d5 = st.columns(5)
    n_calls = int(
        d1.number_input("Evaluations", min_value=2, max_value=500, value=30, step=1, key="opt_n_calls")
    )
    n_init = int(
        d2.number_input("Initial points", min_value=1, max_value=100, value=8, step=1, key="opt_n_init")
    )
    seed = int(d3.number_input("Seed", min_value=0, value=0, step=1, key="opt_seed"))
    fs = float(
        d4.number_input("Sample rate (Hz)", min_value=20.0, max_value=5000.0, value=1000.0, key="opt_fs")
    )
    target = d5.number_input("Stop when best J ≤ (blank = never)", value=None, key="opt_target")
    return dict(
        space_text=space_text,
        weights_text=weights_text,
        excitation=road or "pulse",
        road_method=road_method,
        n_calls=n_calls,
        n_init=n_init,
        seed=seed,
        fs=fs,
        target=target,
    )


def render() -> None:
    st.title(TITLE)
    model = sidebar.model()
    if model is None:
        return
    s = _settings_form(model)
    run = st.button("Run optimisation", type="primary", key="opt_run")
    stop_col, info_col = st.columns([1, 4])
    stop_col.button(
        "Stop", key="opt_stop", help="Stops the running optimisation; the evaluations so far are kept."
    )
    if run:
        _run(model, s)
    elif st.session_state.get(PARTIAL_KEY) is not None:
        # A rerun interrupted the run (Stop, or another widget): keep what was evaluated.
        partial = st.session_state.pop(PARTIAL_KEY)
        session.optimisation = partial
        info_col.warning(f"Stopped early after {partial.n_calls} evaluation(s); showing those.")
    result = session.optimisation
    if result is None:
        st.info("Set the parameters, weights and excitation, then press Run optimisation.")
        return
    _show_result(result, state.allowed_store())


def _run(model, s) -> None:
    with state.shown_errors("optimisation settings"):
        space = parse_space(s["space_text"])
        spec = opt.ObjectiveSpec.parse(s["weights_text"])
        bar = st.progress(0.0, text="Evaluating the model's own parameter values…")
        chart = st.empty()
        n_calls, target = s["n_calls"], s["target"]
        del session.optimisation

        def callback(row, so_far):
            st.session_state[PARTIAL_KEY] = so_far
            bar.progress(
                min(row["iteration"] / n_calls, 1.0),
                text=f"Evaluation {row['iteration']} of {n_calls}: J = {row['objective']:.5g}, "
                f"best {so_far.best_objective:.5g}",
            )
            chart.plotly_chart(
                fig_mod.convergence_figure(so_far), width="stretch", key=f"opt_live_{row['iteration']}"
            )
            return not (target is not None and so_far.best_objective <= float(target))

        result = opt.optimize(
            model,
            space,
            spec=spec,
            excitation=s["excitation"],
            road_method=s["road_method"],
            n_calls=n_calls,
            n_initial_points=min(s["n_init"], n_calls),
            seed=s["seed"],
            fs=s["fs"],
            callback=callback,
        )
        st.session_state.pop(PARTIAL_KEY, None)
        session.optimisation = result
        chart.empty()
        bar.progress(
            1.0,
            text=f"Done: {result.n_calls} evaluations"
            + (" (stopped early: target reached)" if result.stopped_early else ""),
        )


def _params_table(result) -> pd.DataFrame:
    names = result.param_names
    ranges = {r.name: r for r in result.space}
    params = result.model.parameters if result.model is not None else {}
    return pd.DataFrame(
        {
            "unit": [params[n].unit.replace("*", "·") if n in params else "-" for n in names],
            "model value": [result.baseline_params[n] for n in names],
            "best": [result.best[n] for n in names],
            "range low": [ranges[n].low for n in names],
            "range high": [ranges[n].high for n in names],
        },
        index=pd.Index(names, name="parameter"),
    )


def _show_result(result, store) -> None:
    st.subheader(
        f"Best of {result.n_calls} evaluations" + (" (stopped early)" if result.stopped_early else "")
    )
    m1, m2, m3 = st.columns(3)
    m1.metric(
        "Best objective J",
        f"{result.best_objective:.5g}",
        delta=f"{result.best_objective - result.baseline_objective:+.4g} vs model",
        delta_color="inverse",
    )
    m2.metric("Model's own J", f"{result.baseline_objective:.5g}")
    m3.metric("Evaluations", result.n_calls)
    st.caption(
        f"J = {result.spec.describe()} (minimised; RMS accelerations at {result.settings['fs']:g} Hz, "
        f"{result.settings['excitation']['kind']} excitation, method {result.method})."
    )
    diag = opt.bound_diagnostics(result)
    if diag.message:
        st.warning(diag.message)
    st.dataframe(_params_table(result), width="stretch")
    st.caption(
        "Sensitivity at the best point: the change of J per +10 % of each parameter's range "
        "(one-sided at a bound)."
    )
    st.dataframe(diag.sensitivity.set_index("parameter"), width="stretch")
    unit = result.model.acceleration_unit if result.model is not None else (lambda d: "")
    rms = pd.DataFrame(
        {
            "unit": {d: unit(d) for d in result.best_rms},
            "model's RMS": result.baseline_rms,
            "best RMS": result.best_rms,
        }
    )
    rms.index.name = "DOF"
    st.dataframe(rms, width="stretch")
    st.plotly_chart(fig_mod.convergence_figure(result), width="stretch", key="opt_convergence")
    _maps_and_curves(result)
    with st.expander("History of every evaluation"):
        st.dataframe(result.history, width="stretch")
    _downloads(result, store)


def _maps_and_curves(result) -> None:
    if len(result.param_names) >= 2 and result.n_calls >= 2:
        with state.shown_errors("parameter maps"), st.spinner("Parameter maps (GP surrogate)…"):
            maps = opt.objective_maps(result, resolution=25, method="surrogate")
            st.plotly_chart(fig_mod.parameter_maps_figure(result, maps), width="stretch", key="opt_maps")
    with state.shown_errors("before/after"), st.spinner("Simulating before and after…"):
        runs = opt.before_after(result)
        dofs = [d for d in result.spec.weights if d in runs[0].acceleration.columns] or ["x1"]
        st.plotly_chart(
            fig_mod.before_after_figure(result, runs, dofs=dofs), width="stretch", key="opt_before_after"
        )


def _downloads(result, store) -> None:
    from harvib.base.jsonable import jsonable

    c1, c2, c3 = st.columns(3)
    c1.download_button(
        "Download run (JSON)",
        json.dumps(jsonable(result.to_dict()), indent=2).encode(),
        file_name="optimisation.json",
        mime="application/json",
        key="opt_json",
    )
    if c2.button("Prepare HDF5 download", key="opt_prepare"):
        with state.shown_errors("download"), tempfile.TemporaryDirectory(prefix="harvib-bo-") as tmp_dir:
            tmp = Path(tmp_dir) / "optimisation.h5"
            opt.save_optimization(result, tmp)
            st.session_state["_opt_download"] = tmp.read_bytes()
    if "_opt_download" in st.session_state:
        c2.download_button(
            "Download run (HDF5)",
            st.session_state["_opt_download"],
            file_name="optimisation.h5",
            mime="application/x-hdf5",
            key="opt_h5",
        )
    if store and c3.button("Save to the open store", key="opt_save"):
        with state.shown_errors("save"), safety.WRITE_LOCK:  # sessions of this server queue
            used = opt.save_optimization(result, store)
            st.success(safety.plain(f"Saved as /optimizations/{used} in {store}"))
