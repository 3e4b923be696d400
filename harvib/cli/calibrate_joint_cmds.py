"""``harvib calibrate --joint``: every channel with a point at once (vector Whittle likelihood; issue 23)."""

from __future__ import annotations

import sys

from harvib.base.errors import HarvibError
from harvib.cli.common import format_table


def joint_result(args, model, ranges, band: tuple[float, float], spec=None):
    """The joint calibration of ``harvib calibrate --joint`` (model, ranges and outputs checked by the caller),
    each channel's verdict before and after attached (``toolkit.calibrate_check.with_verdicts``, ``spec``)."""
    from toolkit.calibrate_check import with_verdicts
    from toolkit.calibrate_inputs import joint_series_from_store
    from toolkit.calibrate_joint import calibrate_joint
    from toolkit.channel_points import csd_from_store

    if args.road != "per-run":
        raise HarvibError("--joint: the road level is one per recording (--road per-run)")
    runs = csd_from_store(
        args.store,
        args.recording,
        model,
        channels=args.channels,
        point=args.point,
        speed_m_s=args.speed,
        band=band,
        resolution_hz=args.resolution,
    )
    progress = None if args.json else (lambda m: print(f"calibrate: {m}", file=sys.stderr, flush=True))
    result = calibrate_joint(
        model,
        runs,
        ranges,
        psd_model=args.psd_model,
        tracks=args.tracks,
        seed=args.seed,
        progress=progress,
        accept_bound=args.accept_bound,
    )
    return with_verdicts(result, joint_series_from_store(args.store, runs), spec=spec, progress=progress)


def joint_text(result, payload: dict, save: str | None) -> str:
    """The human-readable table of a joint calibration: estimates, then per recording and channel the fit."""
    rows = [
        [e.name, e.initial, e.value, e.ci95[0], e.ci95[1], "yes" if e.identifiable else f"no ({e.reason})"]
        for e in result.estimates
    ]
    fits = [
        [
            b.run,
            b.channel,
            b.point,
            f"{b.rms_error_pct:.3g}",
            f"{a.rms_error_pct:.3g}",
            b.deviance_per_bin,
            a.deviance_per_bin,
            a.noise_rms_m_s2,
            b.verdict,
            a.verdict,
        ]
        for b, a in zip(result.before, result.after, strict=True)
    ]
    runs = result.runs
    return "\n".join(
        [
            f"joint calibration: {sum(len(r.channels) for r in runs)} channels in {len(runs)} recordings "
            "(vector Whittle likelihood; road level per recording and sensor noise per channel profiled out)",
            format_table(rows, ["parameter", "before", "after", "ci95 low", "ci95 high", "identifiable"]),
            "",
            format_table(
                fits,
                [
                    "recording",
                    "channel",
                    "point",
                    "band RMS err before %",
                    "after %",
                    "deviance/bin before",
                    "after",
                    "noise RMS (m/s²)",
                    "verdict before",
                    "verdict after",
                ],
            ),
            "verdict: toolkit.validation on the model simulated at each channel's point (road fitted to the "
            "channel's RMS), as compare judges each channel",
            *failed_lines(result),
            f"\nobjective: -log L {result.objective['neg_log_likelihood']:.6g} over {result.objective['n_bins']} bins, "
            f"{result.objective['evaluations']} evaluations, {result.objective['elapsed_s']:.1f} s",
        ]
        + ([f"updated model written to {payload['updated_model']}"] if "updated_model" in payload else [])
        + ([f"result with spectra written to {payload['saved']}"] if save else [])
    )


def failed_lines(result) -> list[str]:
    """``  FIT before|after: fails CRITERIA`` for each checked fit (recording, or recording/channel) that fails."""
    return [
        f"  {r.key} {when}: fails {'; '.join(r.check.validation.failed)}"
        for when, fits in (("before", result.before), ("after", result.after))
        for r in fits
        if r.check is not None and not r.check.validation.passed
    ]
