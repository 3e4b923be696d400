"""``harvib frf``: frequency-response functions between channels and the model's modes (thin: ``toolkit.transfer``)."""

from __future__ import annotations

from harvib.base.errors import HarvibError
from harvib.cli.common import add_json_flag, emit, format_table


def register(sub) -> None:
    p = sub.add_parser("frf", help="H1/H2 FRF with coherence and confidence between two channels; peaks vs model modes")
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording")
    p.add_argument("--input", required=True, metavar="CH", help="input channel (name or axis)")
    p.add_argument("--output", required=True, metavar="CH[,CH...]",
                   help="output channel(s); several give a MAC against the model's mode shapes")  # fmt: skip
    p.add_argument("--other-recording", default=None, metavar="R",
                   help="take the output channel(s) from this recording of the store (same fs)")  # fmt: skip
    p.add_argument("--resolution", type=float, default=0.25, metavar="HZ", help="bin spacing (default 0.25 Hz)")
    p.add_argument("--confidence", type=float, default=0.95, help="confidence level of the H1 band (default 0.95)")
    p.add_argument("--fmax", type=float, default=None, metavar="HZ", help="highest peak frequency (default fs/2)")
    g = p.add_argument_group("compare the peaks with a model's modes")
    g.add_argument("--model", default=None, metavar="MODEL.toml")
    g.add_argument("--points", default=None, metavar="BODY:LONG:LAT[;...]",
                   help="the model point of each output channel, ';'-separated, e.g. frame:3.5:0;frame:0.6:1")  # fmt: skip
    add_json_flag(p)
    p.set_defaults(func=cmd_frf)


def cmd_frf(args) -> int:
    from harvib.cli.signal_cmds import _recording, _store
    from toolkit.model import load_model, parse_point
    from toolkit.transfer import frf, frf_peaks, mode_table

    store = _store(args.store)
    name, rec = _recording(store, args.recording)
    x_ch = rec.channel(args.input)
    notes = []
    out_rec, out_name = rec, name
    if args.other_recording:
        out_name, out_rec = _recording(store, args.other_recording)
        if out_rec.fs != rec.fs:
            raise HarvibError(f"--other-recording {out_name!r} samples at {out_rec.fs:g} Hz, {name!r} at {rec.fs:g} Hz: "
                              "an FRF needs one sample rate")
        if out_rec.n_samples != rec.n_samples:
            notes.append(f"{name!r} has {rec.n_samples} samples and {out_name!r} {out_rec.n_samples}: the FRF uses the "
                         "first samples both hold (the records are taken to start together)")
    out_chs = [out_rec.channel(c.strip()) for c in args.output.split(",") if c.strip()]
    if not out_chs:
        raise HarvibError("--output: expected one or more channel names, e.g. CH3 or CH2,CH3")
    n = min(rec.n_samples, out_rec.n_samples)
    try:
        resps = [frf(x_ch.data[:n], ch.data[:n], rec.fs, resolution_hz=args.resolution, confidence=args.confidence,
                     input_name=f"{name}/{x_ch.name}", output_name=f"{out_name}/{ch.name}", input_unit=x_ch.unit,
                     output_unit=ch.unit) for ch in out_chs]  # fmt: skip
    except HarvibError as exc:
        raise HarvibError(str(exc).replace("resolution_hz=", "--resolution ").replace("confidence=", "--confidence ")) from None
    payload = {"recording": name, "input": x_ch.name, "outputs": {}, "warnings": notes}
    text = [f"{name}: FRF of {', '.join(c.name for c in out_chs)} per {x_ch.name} ({rec.fs:g} Hz, "
            f"{resps[0].resolution_hz:.4g} Hz bins, {resps[0].n_segments} segments, "
            f"{resps[0].n_independent:.1f} independent averages, {100 * args.confidence:g} % band)"]  # fmt: skip
    for ch, r in zip(out_chs, resps, strict=True):
        peaks = frf_peaks(r, fmax_hz=args.fmax)
        payload["outputs"][ch.name] = {**r.to_dict(), "peaks": [p.__dict__ for p in peaks]}
        text.append(f"\n{ch.name} [{r.unit}] peaks:")
        text.append(format_table([[p.frequency_hz, p.magnitude, p.coherence, p.damping_ratio] for p in peaks],
                                 ["frequency (Hz)", "|H1|", "coherence", "damping ratio (half-power)"]))  # fmt: skip
    if args.model or args.points:
        if not (args.model and args.points):
            raise HarvibError("--model and --points go together: the model and the point of each output channel")
        points = [parse_point(t, "--points") for t in args.points.split(";") if t.strip()]
        if len(points) != len(out_chs):
            raise HarvibError(f"--points: {len(points)} point(s) for {len(out_chs)} output channel(s); give one each")
        model = load_model(args.model)
        for b, _, _ in points:
            model.body(b)
        table = mode_table(resps, model, points, fmax_hz=args.fmax)
        payload["mode_table"] = table.reset_index().to_dict(orient="records")
        text.append(f"\nmeasured peaks vs the modes of {model.name} seen at {', '.join(table.attrs['points'])}:")
        text.append(format_table([[i, *row.to_list()] for i, row in table.iterrows()], ["peak", *table.columns]))
    text += [f"note: {w}" for w in notes]
    emit(args, payload, "\n".join(text))
    return 0
