"""``harvib calibrate``: fit model stiffness/damping to recordings' spectra (issue 14)."""

from __future__ import annotations

import sys

from harvib.base.errors import HarvibError
from harvib.cli.common import add_json_flag, check_output, emit, format_table, prepare_output


def register(sub) -> None:
    p = sub.add_parser(
        "calibrate",
        help="fit model parameters to the recordings' PSDs (Whittle likelihood, "
        "95 %% intervals, identifiability) and write an updated model copy",
    )
    p.add_argument("model", help="model file (TOML); never overwritten")
    p.add_argument("--store", required=True, metavar="STORE.h5")
    p.add_argument("--recording", action="append", required=True, metavar="R", help="recording name (repeat)")
    p.add_argument(
        "--point",
        default=None,
        metavar="BODY:LONG:LAT",
        help="sensor point, e.g. frame:3.5:0 (used where the recording's metadata has none)",
    )
    p.add_argument(
        "--speed",
        type=float,
        default=None,
        metavar="M_S",
        help="forward speed in m/s (used where the recording's metadata has none)",
    )
    p.add_argument(
        "--channel", default="Z", metavar="CH", help="vertical acceleration channel or axis (default Z)"
    )
    p.add_argument(
        "--joint",
        action="store_true",
        help="calibrate with every channel that has a point.<channel> (vector Whittle likelihood of the "
        "channels' cross-spectral matrices; docs/test_plan.md)",
    )
    p.add_argument(
        "--channels",
        nargs="+",
        default=None,
        metavar="CH",
        help="with --joint: these channels (each at its point.<channel>, else the recording's point)",
    )
    p.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="NAME=LOW:HIGH[:log]",
        help="parameter to fit and its range, e.g. k4=1000:8000:log (repeat)",
    )
    p.add_argument("--band", default="0.5:25", metavar="FMIN:FMAX", help="fitted band in Hz (default 0.5:25)")
    p.add_argument(
        "--resolution", type=float, default=0.1, metavar="HZ", help="Welch bin spacing (default 0.1 Hz)"
    )
    p.add_argument(
        "--road",
        choices=["per-run", "shared"],
        default="per-run",
        help="road roughness G_q(n0): one per recording (default) or one shared",
    )
    p.add_argument(
        "--psd-model",
        choices=["sampled", "continuous"],
        default="sampled",
        help="model PSD of the simulation sampled at the recording's fs (default) or continuous",
    )
    p.add_argument(
        "--tracks", choices=["same", "independent"], default="same", help="wheel tracks (paper: same)"
    )
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of the global search; recording k's verdict simulates its road with seed + k",
    )
    p.add_argument(
        "--validation",
        default=None,
        metavar="SPEC.toml",
        help="validation spec of the before/after verdicts, as for compare (docs/validation.md)",
    )
    p.add_argument(
        "--accept-bound",
        action="store_true",
        help="write an estimate at a range bound (or with several profile minima) to --out anyway; by "
        "default such a parameter is not identifiable and keeps its model value",
    )
    p.add_argument("--out", default=None, metavar="UPDATED.toml", help="write the calibrated model copy here")
    p.add_argument(
        "--overwrite", action="store_true", help="replace an existing --out (never the input model)"
    )
    p.add_argument(
        "--save",
        default=None,
        metavar="CAL.json",
        help="write the full result with the spectra (for harvib report --calibration and the dashboard); "
        "default with --out: UPDATED.calibration.json next to it",
    )
    add_json_flag(p)
    p.set_defaults(func=cmd_calibrate)


def _band(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in text.split(":"))
    except ValueError:
        raise HarvibError(f"--band {text!r}: expected FMIN:FMAX in Hz, e.g. 0.5:25") from None
    if not 0 < lo < hi:
        raise HarvibError(f"--band {text!r}: expected 0 < FMIN < FMAX")
    return lo, hi


def _write_outputs(args, result) -> tuple[dict, str | None]:
    """(``result.to_json()`` with the updated model and saved result paths, the save path) after writing them."""
    from pathlib import Path

    from toolkit.model_update import save_result, write_updated_model

    payload = result.to_json()
    if args.out:
        out = prepare_output(args.out, "--out")
        payload["updated_model"] = str(write_updated_model(result, out, overwrite=args.overwrite))
    save = args.save or (str(Path(args.out).with_suffix(".calibration.json")) if args.out else None)
    if save:
        payload["saved"] = save_result(
            result, prepare_output(save, "--save"), updated_model=payload.get("updated_model")
        )
    return payload, save


def cmd_calibrate(args) -> int:
    from pathlib import Path

    from toolkit import calibrate
    from toolkit.calibrate_check import with_verdicts
    from toolkit.calibrate_inputs import MissingContextError, series_from_store, spectra_from_store
    from toolkit.model import load_model, parse_point
    from toolkit.validation import load_validation_spec

    model = load_model(args.model)
    spec = load_validation_spec(args.validation) if args.validation else None
    if args.out and Path(args.out).resolve() == Path(args.model).resolve():
        raise HarvibError(f"--out {args.out}: is the input model file; write the calibrated copy elsewhere")
    if args.out and Path(args.out).exists() and not args.overwrite:
        raise HarvibError(f"--out {args.out}: exists; give --overwrite or another name")
    check_output(args.out, "--out")
    check_output(args.save, "--save")  # before the fit, so that a bad folder does not lose it
    if args.point is not None:
        parse_point(args.point)
    ranges = [calibrate.parse_range(t) for t in args.param]
    calibrate.check_ranges(model, ranges)
    band = _band(args.band)
    if args.joint or args.channels:
        from harvib.cli.calibrate_joint_cmds import joint_result, joint_text

        result = joint_result(args, model, ranges, band, spec)
        payload, save = _write_outputs(args, result)
        emit(args, payload, joint_text(result, payload, save))
        return 0
    try:
        spectra = spectra_from_store(
            args.store,
            args.recording,
            model,
            channel=args.channel,
            point=args.point,
            speed_m_s=args.speed,
            band=band,
            resolution_hz=args.resolution,
        )
    except MissingContextError as exc:  # name the flag, not the API argument
        flag = {"point": "--point BODY:LONG:LAT, e.g. frame:3.5:0", "speed_m_s": "--speed M_S"}[exc.field]
        raise HarvibError(
            f"{exc.store}: recording {exc.recording!r}: no {exc.field.replace('_m_s', '')} known "
            f"(not in its metadata); give {flag}"
        ) from None
    except HarvibError as exc:
        raise HarvibError(str(exc).replace("the band's upper edge", "--band's upper edge")) from None
    progress = None if args.json else (lambda m: print(f"calibrate: {m}", file=sys.stderr, flush=True))
    result = calibrate.calibrate(
        model,
        spectra,
        ranges,
        road=args.road.replace("-", "_"),
        accept_bound=args.accept_bound,
        psd_model=args.psd_model,
        tracks=args.tracks,
        seed=args.seed,
        progress=progress,
    )
    result = with_verdicts(
        result,
        series_from_store(args.store, args.recording, channel=args.channel),
        spec=spec,
        progress=progress,
    )
    payload, save = _write_outputs(args, result)
    rows = [
        [e.name, e.initial, e.value, e.ci95[0], e.ci95[1], "yes" if e.identifiable else f"no ({e.reason})"]
        for e in result.estimates
    ]
    fits = [
        [
            b.name,
            b.gq_n0_m3 * 1e6,
            f"{b.rms_error_pct:.3g}",
            a.gq_n0_m3 * 1e6,
            f"{a.rms_error_pct:.3g}",
            b.deviance_per_bin,
            a.deviance_per_bin,
            b.verdict,
            a.verdict,
        ]
        for b, a in zip(result.before, result.after, strict=True)
    ]
    from harvib.cli.calibrate_joint_cmds import failed_lines

    failed = failed_lines(result)
    human = "\n".join(
        [
            format_table(rows, ["parameter", "before", "after", "ci95 low", "ci95 high", "identifiable"]),
            "",
            format_table(
                fits,
                [
                    "recording",
                    "Gq before (1e-6 m^3)",
                    "band RMS err before %",
                    "Gq after (1e-6 m^3)",
                    "band RMS err after %",
                    "deviance/bin before",
                    "after",
                    "verdict before",
                    "verdict after",
                ],
            ),
            "verdict: toolkit.validation on a simulated run (road fitted to the run's RMS), as compare and the reports",
            *failed,
            f"\nobjective: -log L {result.objective['neg_log_likelihood']:.6g} over {result.objective['n_bins']} bins, "
            f"{result.objective['evaluations']} evaluations, {result.objective['elapsed_s']:.1f} s",
        ]
        + ([f"updated model written to {payload['updated_model']}"] if args.out else [])
        + ([f"result with spectra written to {payload['saved']}"] if save else [])
    )
    emit(args, payload, human)
    return 0
