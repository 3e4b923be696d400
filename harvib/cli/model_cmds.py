"""``harvib modes``, ``harvib simulate`` and ``harvib expected-rms``."""

from __future__ import annotations

from harvib.base.errors import HarvibError
from harvib.cli.common import (
    add_json_flag,
    check_output,
    emit,
    format_table,
    parse_assignments,
    prepare_output,
    say,
)


def register(sub) -> None:
    p = sub.add_parser("modes", help="natural frequencies, damping ratios, dominant DOFs, rigid-body modes")
    _model_argument(p)
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a named parameter")
    p.add_argument(
        "--points",
        action="store_true",
        help="list the measurement points the model accepts: every body (BODY or BODY:LONG:LAT) with "
        "its DOFs and the attachment points of its connections (for point.<channel> and harvib plan)",
    )
    add_json_flag(p)
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("simulate", help="simulate the model under road/pulse excitation and internal sources")
    _model_argument(p)
    p.add_argument("--excitation", choices=["road", "pulse", "none"], default="road")
    _road_options(p)
    p.add_argument("--duration", type=float, default=None, help="seconds (default 30 road, 10 pulse)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--no-internal",
        action="store_true",
        help="switch the model's internal sine sources off (on by default, as in every command)",
    )
    p.add_argument(
        "--road-method", choices=["filtered_white_noise", "harmonic"], default="filtered_white_noise"
    )
    p.add_argument("--out", help="write the run (with all inputs) to this HDF5 file")
    p.add_argument("--name", help="name of the run in --out (default from excitation and seed)")
    add_json_flag(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("expected-rms", help="exact stationary RMS under the random road (no Monte Carlo)")
    _model_argument(p)
    _road_options(p)
    p.add_argument(
        "--no-internal",
        action="store_true",
        help="leave out the internal sources' steady-state response (on by default, as in every command)",
    )
    add_json_flag(p)
    p.set_defaults(func=cmd_expected_rms)


def _model_argument(p) -> None:
    p.add_argument(
        "model",
        nargs="?",
        default=None,
        help="model file (TOML); default: the paper's model shipped with harvib (harvib reproduce uses it)",
    )


def _road_options(p) -> None:
    from toolkit.defaults import FS_HZ, ROAD_CLASS, SPEED_M_S

    p.add_argument("--road-class", default=ROAD_CLASS, help="ISO 8608 class A..H (geometric mean G_q(n0))")
    p.add_argument(
        "--gq-n0", type=float, default=None, help="roughness coefficient G_q(n0) in m^3 (overrides class)"
    )
    p.add_argument(
        "--speed", type=float, default=SPEED_M_S, help=f"forward speed, m/s (paper: {SPEED_M_S:g})"
    )
    p.add_argument("--fs", type=float, default=FS_HZ, help="sample rate, Hz (the RMS depends on it)")
    p.add_argument(
        "--tracks",
        choices=["same", "independent", "correlated"],
        default="same",
        help="left/right wheel tracks: one track for both (the paper), independent, or correlated",
    )
    p.add_argument(
        "--track-correlation", type=float, default=0.0, help="correlation of the tracks (correlated)"
    )
    p.add_argument(
        "--set", action="append", metavar="NAME=VALUE", help="override a named parameter, e.g. k4=3949"
    )


def _model(args):
    from toolkit.model import PAPER_MODEL_PATH, load_model

    model = load_model(args.model or PAPER_MODEL_PATH)
    return model.with_params(parse_assignments(args.set, "--set"))


def _road(args, **extra):
    from toolkit.excitation import RoadExcitation

    return RoadExcitation(
        road_class=args.road_class,
        gq_n0_m3=args.gq_n0,
        speed_m_s=args.speed,
        tracks=args.tracks,
        track_correlation=args.track_correlation,
        **extra,
    )


def _sources_warning(args, model, payload: dict) -> None:
    """The internal sources' force-unit caveat: on stderr, and in the JSON's ``warnings``."""

    from toolkit.paper import internal_sources_note

    note = internal_sources_note(model)
    payload["warnings"] = [note] if note else []
    if note and not getattr(args, "json", False):
        say(f"warning: {note}")


def cmd_modes(args) -> int:
    from toolkit.modes import modal_analysis

    model = _model(args)
    if args.points:
        return _points(args, model)
    ma = modal_analysis(model)
    rows = [
        [i, r.frequency_hz, r.damped_frequency_hz, r.damping_ratio, r.dominant_dof]
        for i, r in ma.modes.iterrows()
    ]
    text = f"{model.name}: modes\n" + format_table(
        rows, ["mode", "f_n (Hz)", "f_d (Hz)", "zeta", "dominant DOF"]
    )
    for rb in ma.rigid_body_modes:
        text += f"\nrigid-body mode (0 Hz): {rb['description']}"
    if ma.hint:
        text += f"\nhint: {ma.hint}"
    payload = ma.to_dict()
    _sources_warning(args, model, payload)
    emit(args, payload, text)
    return 0


def _points(args, model) -> int:
    from toolkit.plan import body_points

    bodies = [
        {
            "body": b.name,
            "dofs": [d for d in (b.heave, b.pitch, b.roll) if d],
            "moves": "heave, pitch and roll"
            if b.pitch and b.roll
            else ("heave and pitch" if b.pitch else ("heave and roll" if b.roll else "heave")),
            "points": body_points(model, b.name),
        }
        for b in model.bodies
    ]
    rows = [[b["body"], ", ".join(b["dofs"]), ", ".join(b["points"])] for b in bodies]
    text = (
        f"{model.name}: measurement points (BODY:LONGITUDINAL_M:LATERAL_M; a bare BODY is BODY:0:0). Any "
        "offset is accepted on a body that pitches or rolls; on a heave-only body every point reads the same.\n"
        + format_table(rows, ["body", "DOFs", "reference and attachment points"])
    )
    emit(args, {"bodies": bodies}, text)
    return 0


def _rms_text(model, rms, title: str) -> str:
    rows = [[d, float(v), model.acceleration_unit(d)] for d, v in rms.items()]
    return title + "\n" + format_table(rows, ["DOF", "RMS acceleration", "unit"])


def cmd_simulate(args) -> int:
    from toolkit.excitation import NoExcitation, PulseExcitation
    from toolkit.simulate import save_simulation, simulate

    check_output(args.out, "--out")
    model = _model(args)
    if args.excitation == "road":
        exc = _road(args, method=args.road_method)
    elif args.excitation == "pulse":
        exc = PulseExcitation()
    else:
        exc = NoExcitation()
    duration = args.duration if args.duration is not None else (10.0 if args.excitation == "pulse" else 30.0)
    result = simulate(
        model, exc, duration_s=duration, fs=args.fs, seed=args.seed, internal_sources=not args.no_internal
    )
    payload = {
        "rms": result.rms_acceleration.to_dict(),
        "excitation": exc.to_dict(),
        "fs": args.fs,
        "duration": duration,
        "seed": args.seed,
        "internal_sources": not args.no_internal,
    }
    title = f"{model.name}: {exc.kind} excitation, {duration:g} s at {args.fs:g} Hz, seed {args.seed}"
    if args.out:
        name = save_simulation(result, prepare_output(args.out, "--out"), args.name)
        payload["out"], payload["name"] = args.out, name
        title += f"\nwritten to {args.out} as simulations/{name}"
    if not args.no_internal:
        _sources_warning(args, model, payload)
    emit(args, payload, _rms_text(model, result.rms_acceleration, title))
    return 0


def cmd_expected_rms(args) -> int:
    from toolkit.stationary import expected_rms

    model = _model(args)
    road = _road(args)
    if args.fs <= 0:
        raise HarvibError(f"--fs {args.fs}: expected a positive sample rate")
    rms = expected_rms(model, road, fs=args.fs, internal_sources=not args.no_internal)
    payload = {
        "rms": rms.to_dict(),
        "excitation": road.to_dict(),
        "fs": args.fs,
        "duration": None,
        "internal_sources": not args.no_internal,
    }
    title = (
        f"{model.name}: stationary RMS, ISO 8608 class {road.road_class} (G_q(n0) = {road.gq_n0:.3g} m³), "
        f"{road.speed_m_s:g} m/s, records sampled at {args.fs:g} Hz"
    )
    emit(args, payload, _rms_text(model, rms, title))
    return 0
