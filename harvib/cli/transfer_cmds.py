"""``harvib frf`` (FRFs between channels, peaks vs the model's modes: ``toolkit.transfer``) and ``harvib contributions``
(source contributions at a model point: ``toolkit.contributions``). Thin: parse, call the API, print."""

from __future__ import annotations

from harvib.base.errors import HarvibError
from harvib.cli.common import add_json_flag, emit, format_table


def register(sub) -> None:
    p = sub.add_parser(
        "frf", help="H1/H2 FRF with coherence and confidence between two channels; peaks vs model modes"
    )
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording")
    p.add_argument("--input", required=True, metavar="CH", help="input channel (name or axis)")
    p.add_argument("--output", required=True, metavar="CH[,CH...]",
                   help="output channel(s); several give a MAC against the model's mode shapes")  # fmt: skip
    p.add_argument("--other-recording", default=None, metavar="R",
                   help="take the output channel(s) from this recording of the store (same fs)")  # fmt: skip
    p.add_argument(
        "--resolution", type=float, default=0.25, metavar="HZ", help="bin spacing (default 0.25 Hz)"
    )
    p.add_argument(
        "--confidence", type=float, default=0.95, help="level of the |H1| and phase intervals (default 0.95)"
    )
    p.add_argument(
        "--fmax",
        type=float,
        default=None,
        metavar="HZ",
        help="highest peak frequency (default fs/2; the modal identification: 20 Hz)",
    )
    g = p.add_argument_group("compare the peaks with a model's modes")
    g.add_argument("--model", default=None, metavar="MODEL.toml")
    g.add_argument("--points", default=None, metavar="BODY:LONG:LAT[;...]",
                   help="the model point of each output channel, ';'-separated, e.g. frame:3.5:0;frame:0.6:1")  # fmt: skip
    add_json_flag(p)
    p.set_defaults(func=cmd_frf)
    register_contributions(sub)


def cmd_frf(args) -> int:
    from harvib.cli.common import open_store, pick_recording
    from toolkit import modal_id
    from toolkit.labels import labelled
    from toolkit.model import load_model, parse_point
    from toolkit.quality import hum_frequencies_hz
    from toolkit.transfer import frf, frf_peaks, identify, mains_lines_in, mode_table

    store = open_store(args.store)
    name, rec = pick_recording(store, args.recording)
    x_ch = rec.channel(args.input)
    notes = []
    out_rec, out_name = rec, name
    if args.other_recording:
        out_name, out_rec = pick_recording(store, args.other_recording)
        if out_rec.fs != rec.fs:
            raise HarvibError(
                f"--other-recording {out_name!r} samples at {out_rec.fs:g} Hz, {name!r} at {rec.fs:g} Hz: "
                "an FRF needs one sample rate"
            )
        if out_rec.n_samples != rec.n_samples:
            notes.append(
                f"{name!r} has {rec.n_samples} samples and {out_name!r} {out_rec.n_samples}: the FRF uses the "
                "first samples both hold (the records are taken to start together)"
            )
    out_chs = [out_rec.channel(c.strip()) for c in args.output.split(",") if c.strip()]
    if not out_chs:
        raise HarvibError("--output: expected one or more channel names, e.g. CH3 or CH2,CH3")
    n = min(rec.n_samples, out_rec.n_samples)
    try:
        resps = [frf(x_ch.data[:n], ch.data[:n], rec.fs, resolution_hz=args.resolution, confidence=args.confidence,
                     input_name=f"{name}/{x_ch.name}", output_name=f"{out_name}/{ch.name}", input_unit=x_ch.unit,
                     output_unit=ch.unit) for ch in out_chs]  # fmt: skip
    except HarvibError as exc:
        raise HarvibError(
            str(exc).replace("resolution_hz=", "--resolution ").replace("confidence=", "--confidence ")
        ) from None
    payload = {"recording": name, "input": x_ch.name, "outputs": {}, "warnings": notes}
    text = [f"{name}: FRF of {', '.join(c.name for c in out_chs)} per {x_ch.name} ({rec.fs:g} Hz, "
            f"{resps[0].resolution_hz:.4g} Hz bins, {resps[0].n_segments} segments, "
            f"{resps[0].n_independent:.1f} independent averages; {100 * args.confidence:g} % intervals of |H1| and of "
            "its phase, each at its own level)"]  # fmt: skip
    hum_hz = sorted(set(mains_lines_in(resps)) | set(hum_frequencies_hz([x_ch], rec.fs))
                    | set(hum_frequencies_hz(out_chs, out_rec.fs)))  # fmt: skip
    payload["hum_lines_hz"] = hum_hz
    for ch, r in zip(out_chs, resps, strict=True):
        peaks = frf_peaks(r, fmax_hz=args.fmax, mains_hz=hum_hz)
        payload["outputs"][ch.name] = {**r.to_dict(), "peaks": [p.__dict__ for p in peaks]}
        text.append(f"\n{ch.name} [{r.unit}] peaks:")
        text.append(format_table([[p.frequency_hz, p.magnitude, p.coherence, p.damping_ratio] for p in peaks],
                                 ["frequency (Hz)", "|H1|", "coherence", "damping ratio (half-power)"]))  # fmt: skip
    if args.model or args.points:
        if not (args.model and args.points):
            raise HarvibError(
                "--model and --points go together: the model and the point of each output channel"
            )
        points = [parse_point(t, "--points") for t in args.points.split(";") if t.strip()]
        if len(points) != len(out_chs):
            raise HarvibError(
                f"--points: {len(points)} point(s) for {len(out_chs)} output channel(s); give one each"
            )
        model = load_model(args.model)
        for b, _, _ in points:
            model.body(b)
        ident = identify(resps, fmax_hz=args.fmax, mains_hz=hum_hz)
        table = mode_table(resps, model, points, identification=ident)
        payload["mode_table"] = table.reset_index().to_dict(orient="records")
        payload["stabilisation"] = ident.diagram.to_dict(orient="records")
        payload["modal_band_hz"] = [ident.fmin_hz, ident.fmax_hz]
        payload["excluded_mains_hz"] = list(ident.excluded_mains_hz)
        payload["below_noise"] = [
            {"frequency_hz": f, "damping_ratio": z, "snr": r} for f, z, r in ident.below_noise
        ]
        shown = labelled(table, resps[0].unit)
        text.append(f"\nmodes identified by pLSCF ({ident.fmin_hz:g}-{ident.fmax_hz:g} Hz, orders 1-"
                    f"{int(ident.diagram['order'].max()) if len(ident.diagram) else 0}; {modal_id.selection_rule()}) "
                    f"vs the modes of {model.name} seen at {', '.join(table.attrs['points'])} (paired one to one "
                    "within 25 %; '-': no model mode explains it):")  # fmt: skip
        cells = [
            [i, *("-" if isinstance(v, float) and v != v else v for v in row)] for i, row in shown.iterrows()
        ]
        text.append(format_table(cells, ["mode", *shown.columns]))
        if ident.below_noise:
            text.append(
                f"left out as fits to noise (peak contribution < {modal_id.MIN_SNR:g} x the FRF's random error): "
                + ", ".join(f"{f:.4g} Hz (zeta {z:.3g}, {r:.2g}x)" for f, z, r in ident.below_noise)
            )
        if ident.excluded_mains_hz:
            text.append(
                "mains lines left out of the identification (Hz): "
                + ", ".join(f"{f:g}" for f in ident.excluded_mains_hz)
            )
    if hum_hz:
        text.append("mains hum lines (toolkit.quality, docs/quality.md) left out of the peaks (Hz): "
                    + ", ".join(f"{f:.2f}" for f in hum_hz))  # fmt: skip
    text += [f"note: {w}" for w in notes]
    emit(args, payload, "\n".join(text))
    return 0


def register_contributions(sub) -> None:
    from toolkit.defaults import FS_HZ, ROAD_CLASS, SPEED_M_S

    p = sub.add_parser("contributions", help="mean square at a model point from the road and each internal source, "
                                             "per 1/3-octave band (exact, frequency domain)")  # fmt: skip
    p.add_argument("model", metavar="MODEL.toml")
    p.add_argument("--point", required=True, metavar="BODY:LONG_M:LAT_M", help="e.g. frame:3.5:0")
    p.add_argument("--road-class", default=ROAD_CLASS, help=f"ISO 8608 class A..H (default {ROAD_CLASS})")
    p.add_argument(
        "--gq-n0", type=float, default=None, metavar="M3", help="G_q(n0) in m^3 (overrides the class)"
    )
    p.add_argument(
        "--speed",
        type=float,
        default=SPEED_M_S,
        metavar="M_S",
        help=f"forward speed, m/s (default {SPEED_M_S:g})",
    )
    p.add_argument("--tracks", choices=["same", "independent", "correlated"], default="same")
    p.add_argument("--track-correlation", type=float, default=0.0)
    p.add_argument(
        "--fs",
        type=float,
        default=FS_HZ,
        metavar="HZ",
        help=f"sample rate of the records (default {FS_HZ:g})",
    )
    p.add_argument("--no-internal", action="store_true", help="switch the internal sources off")
    p.add_argument(
        "--set", action="append", metavar="NAME=VALUE", help="override a parameter (the 'before' design)"
    )
    p.add_argument("--after-set", action="append", metavar="NAME=VALUE",
                   help="a design change: the same decomposition after these overrides, and the change")  # fmt: skip
    add_json_flag(p)
    p.set_defaults(func=cmd_contributions)


def cmd_contributions(args) -> int:
    from harvib.cli.common import parse_assignments
    from toolkit.contributions import design_change, source_contributions
    from toolkit.excitation import RoadExcitation
    from toolkit.model import load_model, parse_point

    model = load_model(args.model).with_params(parse_assignments(args.set, "--set"))
    point = parse_point(args.point)
    model.body(point[0])
    road = RoadExcitation(road_class=args.road_class, gq_n0_m3=args.gq_n0, speed_m_s=args.speed, tracks=args.tracks,
                          track_correlation=args.track_correlation)  # fmt: skip
    kw = {"fs": args.fs, "internal_sources": not args.no_internal}
    try:
        if args.after_set:
            after_model = model.with_params(parse_assignments(args.after_set, "--after-set"))
            before, after, change = design_change(model, after_model, point, road, **kw)
        else:
            before, after, change = source_contributions(model, point, road, **kw), None, None
    except HarvibError as exc:
        raise HarvibError(str(exc).replace("fs=", "--fs ")) from None
    from toolkit.paper import internal_sources_note

    payload = before.to_dict()
    unit_note = internal_sources_note(model) if kw["internal_sources"] else None
    payload["warnings"] = [*([unit_note] if unit_note else []), *before.notes]
    text = [f"{model.name} at {before.point}, ISO 8608 class {args.road_class} at {args.speed:g} m/s, fs {args.fs:g} Hz: "
            f"total RMS {before.total_rms_m_s2:.4g} m/s²"]  # fmt: skip
    rms = before.rms_m_s2()
    ms = before.mean_square_m2_s4
    text.append(format_table([[s, rms[s], 100 * ms[s] / before.total_mean_square_m2_s4] for s in rms.index],
                             ["source", "RMS (m/s²)", "% of mean square"]))  # fmt: skip
    top = before.bands.sum(axis=0).sort_values(ascending=False).index[:5]
    text.append(
        "strongest 1/3-octave bands (Hz): "
        + ", ".join(
            f"{b} ({before.bands[b].idxmax()} {100 * before.bands[b].max() / before.bands[b].sum():.0f} %)"
            for b in top
        )
    )
    if after is not None:
        payload["after"] = after.to_dict()
        payload["change"] = change.reset_index(names="source").to_dict(orient="records")
        text.append(f"\nafter {', '.join(args.after_set)}: total RMS {after.total_rms_m_s2:.4g} m/s²")
        text.append(format_table([[s, *row.to_list()] for s, row in change.iterrows()],
                                 ["source", "RMS before (m/s²)", "RMS after (m/s²)", "change (%)"]))  # fmt: skip
    if before.rigid_body_excluded:
        text.append(
            "the lines' shares are those of the flexible response: the rigid-body part is left out (below)"
        )
    text += [f"note: {w}" for w in payload["warnings"]]
    emit(args, payload, "\n".join(text))
    return 0
