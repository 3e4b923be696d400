"""``harvib stats``, ``spectrum``, ``fit-sines``, ``compare`` and ``road-class`` (thin: toolkit does the work)."""

from __future__ import annotations

import contextlib
import math
import warnings

from harvib.base.errors import HarvibError, HarvibWarning
from harvib.cli.common import (
    add_dask_option,
    add_json_flag,
    check_output,
    emit,
    format_table,
    open_store,
    parse_assignments,
    pick_recording,
    prepare_output,
    say,
    write_csv_output,
)


def register(sub) -> None:
    from toolkit.defaults import SPEED_M_S

    p = sub.add_parser(
        "stats", help="time-domain statistics of a recording's channels (Table 6 set and more)"
    )
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording", nargs="?", default=None, help="recording name (default: the only one)")
    p.add_argument("--channel", default=None, metavar="CH", help="channel name or axis X/Y/Z (default: all)")
    p.add_argument(
        "--all", action="store_true", help="every recording: one row per recording x channel with metadata"
    )
    p.add_argument("--csv", default=None, metavar="OUT", help="with --all: write the table to this CSV file")
    add_dask_option(p, "the recordings (with --all)")
    _window_options(p)
    add_json_flag(p)
    p.set_defaults(func=cmd_stats)

    p = sub.add_parser(
        "spectrum", help="Welch PSD (with confidence bounds) or FFT amplitude spectrum of a channel"
    )
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording", nargs="?", default=None, help="recording name (not with --all)")
    p.add_argument(
        "--channel", default=None, metavar="CH", help="channel name or axis X/Y/Z (with --all: default all)"
    )
    p.add_argument(
        "--all",
        action="store_true",
        help="Welch PSD of every channel of every recording (one task per recording, see --dask)",
    )
    add_dask_option(p, "the recordings (with --all)")
    p.add_argument("--method", choices=["welch", "fft"], default="welch")
    p.add_argument(
        "--resolution", type=float, default=0.5, metavar="HZ", help="Welch bin spacing (default 0.5 Hz)"
    )
    p.add_argument("--window", default="hann", help="window name (scipy.signal.get_window), default hann")
    p.add_argument("--confidence", type=float, default=0.95, help="Welch confidence level (default 0.95)")
    p.add_argument("--csv", default=None, metavar="OUT", help="write the spectrum to this CSV file")
    _window_options(p)
    add_json_flag(p)
    p.set_defaults(func=cmd_spectrum)

    p = sub.add_parser(
        "fit-sines", help="fit a sum of sines (amplitude, frequency, phase with standard errors)"
    )
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording")
    p.add_argument("--channel", required=True, metavar="CH")
    p.add_argument(
        "--n-sines", type=int, default=None, metavar="K", help="number of sines (default: automatic)"
    )
    p.add_argument("--fmin", type=float, default=None, metavar="HZ")
    p.add_argument("--fmax", type=float, default=None, metavar="HZ")
    p.add_argument("--method", choices=["nls", "peak-interval"], default="nls",
                   help="nls (default) or the paper's peak-interval method (baseline)")  # fmt: skip
    _window_options(p)
    g = p.add_argument_group("save the fit as an internal source of a model file")
    g.add_argument("--save-source", default=None, metavar="MODEL.toml", help="model file to extend")
    g.add_argument("--body", default=None, help="body the source acts on (a body name of the model)")
    g.add_argument("--source-name", default=None, help="name of the new source")
    g.add_argument("--model-out", default=None, metavar="OUT.toml", help="where to write the extended model")
    g.add_argument("--force-per-unit", type=float, default=1.0,
                   help="N per signal unit (1 = the paper's convention; a mass in kg for F = m a)")  # fmt: skip
    g.add_argument("--resolvable-only", action="store_true", help="leave out terms the record cannot resolve")
    g.add_argument(
        "--accept-mains",
        action="store_true",
        help="also save terms at a mains frequency (50/60 Hz and harmonics; left out by default: "
        "they are usually hum, docs/quality.md)",
    )
    add_json_flag(p)
    p.set_defaults(func=cmd_fit_sines)

    p = sub.add_parser("compare", help="measured vs simulated: Table 6 statistics, RMS error, per-band ratio")
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording")
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument(
        "--channel",
        action="append",
        default=None,
        metavar="CH",
        help="measured channel (name or axis); repeat for several: a verdict each and a joint one",
    )
    which.add_argument(
        "--all-channels",
        action="store_true",
        help="every channel with its own point (harvib meta ... --set point.CH=BODY:LONG:LAT)",
    )
    p.add_argument("--sim", required=True, metavar="SIM.h5", help="file holding the simulated run")
    p.add_argument("--sim-name", default=None, help="run name in SIM.h5 (default: the only one)")
    side = p.add_mutually_exclusive_group()
    side.add_argument("--dof", default=None, help="simulated DOF, e.g. x1 (the frame heave)")
    side.add_argument("--point", default=None, metavar="BODY:LONG_M:LAT_M",
                      help="vertical acceleration of a point of a body, e.g. frame:3.5:0 (default: the "
                           "recording's measurement point, harvib meta STORE REC --set point=...)")  # fmt: skip
    p.add_argument(
        "--resolution",
        type=float,
        default=None,
        metavar="HZ",
        help="PSD bin spacing of the bands and the verdict (default: the validation spec's, 0.25)",
    )
    p.add_argument(
        "--bands",
        choices=["octave", "third-octave"],
        default=None,
        help="band set of the per-band table and the verdict (default: the validation spec's, octave)",
    )
    p.add_argument(
        "--validation",
        default=None,
        metavar="SPEC.toml",
        help="validation spec overriding the verdict's default thresholds (docs/validation.md)",
    )
    _window_options(p)
    add_json_flag(p)
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("road-class", help="road roughness G_q(n0) and ISO 8608 class matching a measured RMS")
    p.add_argument("model", metavar="MODEL.toml")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--rms", type=float, default=None, metavar="M_S2", help="measured RMS acceleration, m/s²"
    )
    src.add_argument(
        "--store", default=None, metavar="STORE.h5", help="take the RMS of --recording/--channel"
    )
    p.add_argument("--recording", default=None)
    p.add_argument("--channel", default=None, metavar="CH")
    p.add_argument(
        "--speed",
        type=float,
        default=None,
        metavar="M_S",
        help=f"speed, m/s (default: the recording's speed_m_s; the paper's is {SPEED_M_S:g} = {SPEED_M_S * 3.6:.1f} km/h)",
    )
    p.add_argument(
        "--fs",
        type=float,
        default=None,
        metavar="HZ",
        help="sample rate of the RMS (default: the recording's, else 1000)",
    )
    side = p.add_mutually_exclusive_group()
    side.add_argument("--dof", default=None, help="model DOF, e.g. x1")
    side.add_argument(
        "--point",
        default=None,
        metavar="BODY:LONG_M:LAT_M",
        help="point of a body (default: the recording's measurement point)",
    )
    p.add_argument("--no-internal", action="store_true", help="ignore the internal sources' contribution")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a named parameter")
    _window_options(p)
    add_json_flag(p)
    p.set_defaults(func=cmd_road_class)


def _window_options(p) -> None:
    p.add_argument(
        "--start", type=float, default=None, metavar="S", help="window start, s from the record start"
    )
    p.add_argument("--end", type=float, default=None, metavar="S", help="window end, s")
    p.add_argument("--detrend", choices=["none", "constant", "linear"], default="none")
    p.add_argument(
        "--highpass", type=float, default=None, metavar="HZ", help="zero-phase Butterworth high-pass"
    )


def _conditioning(args) -> dict:
    return {"start_s": args.start, "end_s": args.end, "detrend": None if args.detrend == "none" else args.detrend,
            "highpass_hz": args.highpass}  # fmt: skip


@contextlib.contextmanager
def _collected_warnings(out: list[str]):
    """Collect harvib warnings as text (printed on stderr in human mode, returned in JSON)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", HarvibWarning)
        yield
    for w in caught:
        if issubclass(w.category, HarvibWarning):
            out.append(str(w.message))
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)


def _print_warnings(args, notes: list[str]) -> None:
    if not getattr(args, "json", False):
        for note in notes:
            say(f"warning: {note}")


def cmd_stats(args) -> int:
    from toolkit.signals import time_stats

    if args.all:
        from harvib.cli.campaign_cmds import cmd_stats_all

        return cmd_stats_all(args, _conditioning(args))
    if args.csv:
        raise HarvibError("--csv goes with --all (one row per recording x channel)")
    if args.dask:
        raise HarvibError("--dask goes with --all (one task per recording)")
    from toolkit.quality import report_of

    store = open_store(args.store)
    name, rec = pick_recording(store, args.recording)
    quality = report_of(store, name)
    channels = [rec.channel(args.channel)] if args.channel else list(rec.channels)
    out = {}
    notes: list[str] = []
    with _collected_warnings(notes):
        for ch in channels:
            out[ch.name] = time_stats(ch.data, rec.fs, unit=ch.unit, **_conditioning(args)).to_dict()
    rows = [[c, s["max"], s["min"], s["mean"], s["median"], s["peak_to_peak"], s["rms"], s["std"],
             s["crest_factor"], s["kurtosis"], s["skewness"], s["unit"]] for c, s in out.items()]  # fmt: skip
    first = next(iter(out.values()))
    text = (f"{name}: {first['n']} samples at {rec.fs:g} Hz, window {first['start_s']:g}-{first['end_s']:g} s "
            "(kurtosis: Pearson, normal = 3)\n")  # fmt: skip
    text += format_table(rows, ["channel", "max", "min", "mean", "median", "peak-to-peak", "RMS", "std",
                                "crest", "kurtosis", "skewness", "unit"])  # fmt: skip
    text += "\n" + _quality_line(quality)
    _print_warnings(args, notes)
    emit(
        args,
        {
            "recording": name,
            "channels": out,
            "warnings": notes,
            "quality": quality.to_json() if quality else None,
        },
        text,
    )
    return 0


def _quality_line(quality) -> str:
    """The stored quality findings of a recording in one line per finding (docs/quality.md)."""
    if quality is None:
        return "quality: not screened (harvib quality STORE REC)"
    if not quality.count:
        return "quality: no findings"
    return f"quality: {quality.count} finding(s):" + "".join(
        f"\n  {f.kind}: {f.message}" for f in quality.findings
    )


def _channel_segment(args):
    from toolkit.signals import condition

    name, rec = pick_recording(open_store(args.store), args.recording)
    ch = rec.channel(args.channel)
    c = _conditioning(args)
    seg, i0 = condition(ch.data, rec.fs, start_s=c["start_s"], end_s=c["end_s"], detrend_kind=c["detrend"],
                        highpass_hz=c["highpass_hz"])  # fmt: skip
    return name, rec, ch, seg, i0


def cmd_spectrum(args) -> int:

    from toolkit.labels import labelled

    check_output(args.csv, "--csv")
    if args.all:
        from harvib.cli.spectrum_all import cmd_spectrum_all

        return cmd_spectrum_all(args, _conditioning(args))
    if args.dask:
        raise HarvibError("--dask goes with --all (one task per recording)")
    if args.recording is None or args.channel is None:
        raise HarvibError("spectrum needs RECORDING and --channel CH (or --all for every recording)")

    from toolkit.signals import rms
    from toolkit.spectra import amplitude_spectrum, spectral_peaks, welch_psd

    notes: list[str] = []
    with _collected_warnings(notes):
        name, rec, ch, seg, _ = _channel_segment(args)
        if args.method == "welch":
            spec = welch_psd(seg, rec.fs, resolution_hz=args.resolution, window=args.window,
                             confidence=args.confidence, unit=ch.unit)  # fmt: skip
            values = spec["psd"]
        else:
            spec = amplitude_spectrum(seg, rec.fs, window=args.window, unit=ch.unit).to_frame()
            values = spec["amplitude"]
    freqs = spec.index.to_numpy()
    peaks = spectral_peaks(values, n=5)  # one row per peak: neighbouring bins of one peak are merged
    payload = {"recording": name, "channel": ch.name, "unit": ch.unit, "method": args.method,
               **{k: v for k, v in spec.attrs.items()}, "frequency_hz": freqs,
               **{col: spec[col].to_numpy() for col in spec.columns}, "warnings": notes}  # fmt: skip
    what = "PSD" if args.method == "welch" else "amplitude"
    text = f"{name} / {ch.name}: {what} spectrum, {spec.attrs['resolution_hz']:.4g} Hz resolution"
    if args.method == "welch":
        total = math.sqrt(values.sum() * spec.attrs["resolution_hz"])
        text += (
            f", {spec.attrs['n_segments']} segments, {spec.attrs['dof']:.1f} dof, "
            f"{100 * args.confidence:g} % bounds; RMS from PSD {total:.4g} "
            f"(time domain {rms(seg - seg.mean()):.4g})"
        )
    unit = spec.attrs.get("psd_unit", ch.unit) if args.method == "welch" else ch.unit
    rows = [[float(f), float(v)] for f, v in zip(peaks["frequency_hz"], peaks[values.name], strict=True)]
    payload["peaks"] = [{"frequency_hz": f, "value": v} for f, v in rows]
    text += (f"\nstrongest peaks (local maxima, merged within {peaks.attrs['merge_bins']} bins):\n"
             + format_table(rows, ["frequency (Hz)", f"{what} ({unit})"]))  # fmt: skip
    if args.csv:
        write_csv_output(
            labelled(spec, ch.unit), args.csv, "--csv"
        )  # headers in words with units: "PSD ((m/s²)²/Hz)"
        payload["csv"] = args.csv
        text += f"\nwritten to {args.csv}"
    _print_warnings(args, notes)
    emit(args, payload, text)
    return 0


def cmd_fit_sines(args) -> int:
    import numpy as np

    from toolkit.quality import mains_terms, without_mains
    from toolkit.sines import fit_sines, peak_interval_fit, save_fit_as_source
    from toolkit.timeseries import Signal

    check_output(args.model_out, "--model-out")
    notes: list[str] = []
    with _collected_warnings(notes):
        name, rec, ch, seg, i0 = _channel_segment(args)
        # the conditioned window, its first sample at i0: the fit's phases refer to that instant (t0_s)
        sig = Signal(data=seg, fs_hz=rec.fs, t0_s=i0 / rec.fs, unit=ch.unit, name=ch.name, axis=ch.axis)
        if args.method == "nls":
            fit = fit_sines(sig, n_sines=args.n_sines, fmin_hz=args.fmin, fmax_hz=args.fmax)
        else:
            fit = peak_interval_fit(sig)
    var = float(np.var(seg))
    explained = 100 * (1 - fit.residual_rms**2 / var) if var > 0 else math.nan
    payload = {**fit.to_dict(), "recording": name, "channel": ch.name, "unit": ch.unit, "t0_s": i0 / rec.fs,
               "explained_variance_percent": explained}  # fmt: skip
    from harvib.base.numeric import format_se, format_with_se

    mains = mains_terms(fit)
    for sine, m in zip(payload["sines"], mains, strict=True):
        sine["mains_hz"], sine["mains_harmonic"] = m if m else (None, None)
    # each value to the digits its standard error supports (15.36200 ± 0.00012, not 15.36)
    rows = [[format_with_se(c.amplitude, c.amplitude_se), format_se(c.amplitude_se),
             format_with_se(c.frequency_hz, c.frequency_se_hz), format_se(c.frequency_se_hz), c.period_s,
             format_with_se(c.phase_rad, c.phase_se_rad), format_se(c.phase_se_rad),
             "yes" if c.resolvable else "NO", f"MAINS {m[0]:g} Hz x{m[1]}" if m else ""]
            for c, m in zip(fit.components, mains, strict=True)]  # fmt: skip
    text = (f"{name} / {ch.name}: {len(fit.components)} sine(s) by {fit.method}, record {fit.duration_s:g} s at "
            f"{fit.fs:g} Hz (phase at t = {i0 / rec.fs:g} s); offset {fit.offset:.4g}, residual RMS "
            f"{fit.residual_rms:.4g} {ch.unit} (the sines explain {explained:.1f} % of the variance)\n")  # fmt: skip
    text += format_table(rows, ["amplitude", "± se", "frequency (Hz)", "± se", "period (s)", "phase (rad)",
                                "± se", "resolvable", "mains?"])  # fmt: skip
    text += "".join(f"\nnote: {w}" for w in fit.warnings)
    if any(mains):
        text += (
            "\nnote: the terms marked MAINS sit at a mains frequency (50/60 Hz or a harmonic): usually hum "
            "from a ground loop, not a machine source (harvib quality)"
        )
    if args.save_source:
        missing = [o for o, v in (("--body", args.body), ("--source-name", args.source_name),
                                  ("--model-out", args.model_out)) if not v]  # fmt: skip
        if missing:
            raise HarvibError(f"--save-source needs {', '.join(missing)}")
        prepare_output(args.model_out, "--model-out")
        saved = fit if args.accept_mains else without_mains(fit)
        if not saved.components:
            raise HarvibError(
                "every fitted term sits at a mains frequency (hum, docs/quality.md); nothing saved "
                "as a source (--accept-mains saves them anyway)"
            )
        payload["mains_left_out"] = len(fit.components) - len(saved.components)
        out = save_fit_as_source(saved, args.save_source, body=args.body, name=args.source_name,
                                 out_path=args.model_out, force_per_unit=args.force_per_unit,
                                 resolvable_only=args.resolvable_only)  # fmt: skip
        payload["model_out"] = str(out)
        text += f"\nsource {args.source_name!r} on {args.body!r} written with the model to {out}"
        if payload["mains_left_out"]:
            text += (
                f" without the {payload['mains_left_out']} term(s) at a mains frequency "
                "(--accept-mains keeps them)"
            )
    _print_warnings(args, [n for n in notes if n not in fit.warnings])
    emit(args, payload, text)
    return 0


def cmd_compare(args) -> int:
    from harvib.base.units import SI_ACCELERATION
    from toolkit.compare_workflow import compare_recording
    from toolkit.model import parse_point
    from toolkit.quality import report_of, unsafe_summary
    from toolkit.simulate import load_simulation
    from toolkit.validation import ValidationSpec, load_validation_spec, verdict_rows

    spec = load_validation_spec(args.validation) if args.validation else ValidationSpec()
    # one band set and resolution for the table and the verdict: the flags override the spec
    spec = spec.with_overrides(
        **{k: v for k, v in (("bands", args.bands), ("resolution_hz", args.resolution)) if v is not None}
    )
    if args.point:
        parse_point(args.point, "--point")  # a malformed flag named as such
    store = open_store(args.store)
    name, rec = pick_recording(store, args.recording)
    sim = load_simulation(args.sim, args.sim_name)
    notes: list[str] = []
    with _collected_warnings(notes):
        result = compare_recording(
            store,
            name,
            simulation=sim,
            channels=None if args.all_channels else args.channel,
            point=args.point,
            dof=args.dof,
            spec=spec,
            conditioning=_conditioning(args),
            sim_label=args.sim_name or "simulation",
        )
    for note in result.context.overrides:  # an override of the run's own metadata is said, never silent
        say(f"note: recording {name!r}: {note}")
    notes[:0] = list(dict.fromkeys(c.measured.unit_note for c in result.channels if c.measured.unit_note))
    payload = _channel_payload(result.first)  # the first channel's keys at the top, as with one --channel
    payload["channels"] = [
        {"channel": c.channel, "target": c.target.to_dict(), **_channel_payload(c)} for c in result.channels
    ]
    payload["joint"] = result.joint.to_dict()
    payload["warnings"] = notes
    if len(result.channels) == 1:
        text = _channel_text(result.first, name, rec.fs, sim, SI_ACCELERATION, verdict_rows)
    else:
        text = (
            f"measured {name} ({rec.fs:g} Hz), {len(result.channels)} channels, vs simulated "
            f"{args.sim_name or 'simulation'} ({sim.fs:g} Hz)\n"
        )
        table = result.table()
        text += format_table(
            [[c, *row.to_list()] for c, row in table.iterrows()], ["channel", *table.columns]
        )
        text += "".join(
            f"\n{c.channel}: power: {c.verdict.information.get('power_words', c.power_note)}"
            for c in result.channels
        )
    text += (
        f"\njoint verdict ({result.joint.rule}): {result.joint.summary()}" if len(result.channels) > 1 else ""
    )
    unsafe = unsafe_summary(report_of(store, name))
    payload["verdict_unsafe"] = unsafe or None
    if unsafe:
        text += f"\nVERDICT UNSAFE: {unsafe}"
    _print_warnings(args, notes)
    emit(args, payload, text)
    return 0


def _channel_payload(c) -> dict:
    """The JSON of one channel's comparison: Table 6, bands, verdict, power (docs/cli.md, ``compare``)."""
    info = c.verdict.information
    out = {
        **c.comparison.to_dict(),
        "bands": c.bands.reset_index().to_dict(orient="records"),
        "verdict": c.verdict.to_dict(),
    }
    out["power"], out["power_context"] = info.get("power"), info.get("power_context")
    return out


def _channel_text(c, name: str, fs: float, sim, unit: str, verdict_rows) -> str:
    """The text of one channel's comparison (Table 6, bands, verdict, power)."""
    cmp, bands, verdict = c.comparison, c.bands, c.verdict
    source = c.target.describe()
    t6 = cmp.table()
    text = (f"measured {name}/{c.channel} ({fs:g} Hz) vs simulated {source} ({sim.fs:g} Hz); common "
            f"{cmp.fs:g} Hz, {cmp.duration_s:g} s\n")  # fmt: skip
    text += format_table([[r, *t6.loc[r].to_list()] for r in t6.index],
                         ["parameter", f"measured ({unit})", "simulated", "difference"])  # fmt: skip
    text += (f"\nRMS error {cmp.rms_error_percent:.2f} % of measured "
             f"({cmp.rms_error_percent_of_simulated:.2f} % of simulated, the paper's convention)\n\nby band:\n")  # fmt: skip
    text += format_table([[b, r.measured_rms, r.simulated_rms, r.ratio_db, 100 * r.share_of_measured_power, r.coherence]
                          for b, r in bands.iterrows()],
                         ["band", "measured RMS", "simulated RMS", "sim/meas (dB)", "% of measured power",
                          "coherence"])  # fmt: skip
    power = (
        f"power: not computed ({c.power_note})"
        if c.power is None
        else "power: " + verdict.information["power_words"]
    )
    return (text + f"\n\nverdict: {verdict.summary()}\n"
            + format_table(verdict_rows(verdict), ["criterion", "value", "threshold", "result"])
            + "\n(coherence is information only: an independent road realisation has none)\n" + power)  # fmt: skip


def cmd_road_class(args) -> int:
    from harvib.cli.run_metadata import comparison_target, run_speed
    from toolkit.model import load_model, parse_point
    from toolkit.roughness import road_coefficient_from_rms
    from toolkit.signals import time_stats
    from toolkit.timeseries import Signal

    model = load_model(args.model).with_params(parse_assignments(args.set, "--set"))
    notes: list[str] = []
    store = name = None
    with _collected_warnings(notes):
        if args.store:
            if not args.channel:
                raise HarvibError("--store needs --channel (and --recording when the store holds several)")
            store = open_store(args.store)
            name, rec = pick_recording(store, args.recording)
            ch = rec.channel(args.channel)
            sig = Signal.from_channel(ch, fs_hz=rec.fs, where=f"{args.store}: recording {name!r}").in_si()
            if sig.unit_note:
                notes.append(sig.unit_note)
            measured = time_stats(sig.data, rec.fs, **_conditioning(args)).rms
            fs = args.fs or rec.fs
            if args.fs and args.fs != rec.fs:
                raise HarvibError(
                    f"--fs {args.fs:g} differs from the recording's {rec.fs:g} Hz; the RMS is for the recording's"
                )
            origin = f"{name}/{args.channel}"
        else:
            measured, fs, origin = args.rms, args.fs or 1000.0, "--rms"
        kind, target = comparison_target(store, name, point=args.point, dof=args.dof)
        speed = run_speed(store, name, speed=args.speed)
        response = (
            {"point": parse_point(target, "--point" if args.point else f"recording {name!r} point")}
            if kind == "point"
            else {"dof": target}
        )
        est = road_coefficient_from_rms(model, measured, speed_m_s=speed, fs=fs, **response,
                                        internal_sources=not args.no_internal)  # fmt: skip
    payload = {**est.to_dict(), "measured_from": origin, "warnings": notes}
    rng = est.class_range_m3
    text = (f"measured RMS {est.measured_rms:.4g} m/s² ({origin}, {fs:g} Hz) at {est.speed_m_s:.4g} m/s, "
            f"model response: {est.response} [{est.method}]\n"
            f"G_q(n0) = {est.gq_n0_m3:.3g} m³ (n0 = 0.1 /m) -> ISO 8608 class {est.iso_class}"
            + (f" [{rng[0]:.3g}, {rng[1]:.3g}) m³" if rng else "")
            + f"\n(road-only RMS {est.road_rms_at_reference:.4g} m/s² at G_q = {est.reference_gq_n0_m3:.3g} m³; "
            f"internal sources add {est.internal_sources_rms:.3g} m/s² RMS)")  # fmt: skip
    _print_warnings(args, notes)
    emit(args, payload, text)
    return 0
