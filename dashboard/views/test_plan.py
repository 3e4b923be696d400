"""Test plan page: where to put the sensors and how long to record (``toolkit.plan``, issue 23)."""

from __future__ import annotations

import pandas as pd
import streamlit as st

from dashboard import cache, sidebar, state

TITLE = "Test plan"


def _fmt(h) -> str:
    return "not identifiable" if h is None else f"±{100 * h:.3g} %"


def render() -> None:
    st.title(TITLE)
    st.caption(
        "Predicted 95 % intervals of model parameters for every set of sensor points, from the Fisher "
        "information of the multi-channel Whittle likelihood (road level per run and sensor noise as "
        "nuisances). Assumptions and what breaks them: docs/test_plan.md. Same as `harvib plan`."
    )
    from toolkit.defaults import FS_HZ, PLAN_NOISE_RMS_M_S2, ROAD_CLASS, SPEED_M_S

    model = sidebar.model()
    if model is None:
        return
    tunable = [n for n, p in model.parameters.items() if p.range is not None]
    if not tunable:
        st.info("The model file gives no parameter a range = [low, high]; the plan needs one per parameter.")
        return
    params = st.multiselect("Parameters to pin down", tunable, default=tunable, key="plan_params")
    c1, c2, c3, c4 = st.columns(4)
    sensors = c1.number_input("Sensors per set", min_value=1, max_value=4, value=2, key="plan_sensors")
    duration = c2.number_input("Run length (s)", min_value=10.0, value=60.0, step=10.0, key="plan_duration")
    runs = c3.number_input("Runs", min_value=1, value=3, key="plan_runs")
    target = c4.number_input("Target half-width (%)", min_value=0.5, value=10.0, step=1.0, key="plan_target")
    c1, c2, c3, c4 = st.columns(4)
    speed = c1.number_input("Speed (m/s)", min_value=0.05, value=SPEED_M_S, step=0.05, key="plan_speed")
    road_class = c2.selectbox(
        "ISO 8608 road class", list("ABCDEFGH"), index="ABCDEFGH".index(ROAD_CLASS), key="plan_road"
    )
    noise = c3.number_input(
        "Sensor noise RMS (m/s²)",
        min_value=0.001,
        value=PLAN_NOISE_RMS_M_S2,
        step=0.01,
        format="%.3f",
        key="plan_noise",
    )
    fs = c4.number_input("Sample rate (Hz)", min_value=60.0, value=FS_HZ, step=50.0, key="plan_fs")
    cand_text = st.text_input(
        "Extra candidate points (BODY:LONG:LAT, space-separated; every body's reference point "
        "BODY:0:0 is always a candidate)",
        value="frame:3.5:0",
        key="plan_candidates",
    )
    if not params:
        st.info("Pick at least one parameter.")
        return
    with state.shown_errors("test plan"):
        from toolkit.plan import body_layout, body_points, point_position

        settings = (float(duration), int(runs), float(speed), road_class, float(noise), float(fs))
        res = cache.test_plan(
            model.text,
            model.source_path,
            tuple(params),
            tuple(cand_text.split()),
            int(sensors),
            settings,
            float(target) / 100,
        )
        d, few = res.d_optimal, res.fewest_for_target
        dur = res.duration_for_target_s
        st.markdown(
            f"**D-optimal set of {int(sensors)}:** {' + '.join(d.points) if d else 'none'}"
            + (f" (not identifiable: {', '.join(d.unidentifiable)})" if d and d.unidentifiable else "")
            + "  \n"
            f"**Fewest sensors meeting ±{target:g} % at {duration:g} s:** "
            f"{' + '.join(few.points) if few else 'none'}  \n"
            f"**Run length for ±{target:g} %** ({int(runs)} runs): "
            + (f"{dur:g} s" if dur else "not reachable (a parameter stays unidentifiable)")
        )
        best = few or d
        if best is not None:
            st.markdown(
                f"**Validation verdict with {' + '.join(best.points)}:** "
                + cache.plan_power(
                    model.text, model.source_path, tuple(best.points), tuple(res.params), settings
                ).removeprefix("validation verdict of ")
            )
        for body, blind in res.blind.items():
            st.markdown(
                f"**No single {body} sensor can see:** {', '.join(blind) if blind else 'none'} "
                f"(checked at {len(res.reference_points)} {body} points: its reference and attachment points)"
            )
        from dashboard.figures_plan import bodies_figure

        chosen = {}
        same = d is not None and few is not None and set(d.points) == set(few.points)
        for label, pred in (
            (f"D-optimal{f' = fewest for ±{target:g} %' if same else ''}", d),
            (f"fewest for ±{target:g} %", None if same else few),
        ):
            if pred is not None:
                chosen[f"{label}: {' + '.join(pred.points)}"] = [
                    (p, *point_position(model, p)) for p in pred.points
                ]
        first = model.bodies[0].name
        frame_pts = [point_position(model, p) for p in body_points(model, first)]
        st.plotly_chart(bodies_figure(body_layout(model), frame_pts, chosen), width="stretch", key="plan_fig")
        ranked = sorted(res.candidates, key=lambda c: -(c.log_det if c.log_det is not None else -1e300))
        rows = [
            {
                "sensors": " + ".join(c.points),
                **{p: _fmt(c.halfwidth[p]) for p in res.params},
                "log det": c.log_det,
            }
            for c in ranked
        ]
        st.subheader("Every set, best first (D-optimality: log det of the information)")
        st.dataframe(pd.DataFrame(rows), width="stretch", hide_index=True)
