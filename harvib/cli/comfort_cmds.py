"""``harvib comfort``: ISO 2631-1 whole-body vibration of a recording (thin: ``toolkit.comfort`` does the work)."""

from __future__ import annotations

from harvib.base.errors import HarvibError
from harvib.cli.common import add_json_flag, emit, format_table


def register(sub) -> None:
    p = sub.add_parser(
        "comfort", help="ISO 2631-1 whole-body vibration: a_w, crest, MTVV, VDV per axis, a_v, A(8)"
    )
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording")
    p.add_argument("--posture", choices=["seated", "standing"], default="seated",
                   help="seat surface (clause 8.2.2) or standing floor (8.2.3); default seated")  # fmt: skip
    p.add_argument("--duration-h", type=float, default=8.0, metavar="H",
                   help="daily exposure time for A(8) and the daily VDV, hours (default 8)")  # fmt: skip
    p.add_argument("--axes", default=None, metavar="X=CH,Y=CH,Z=CH",
                   help="channel of each axis (default: the recording's X, Y and Z channels)")  # fmt: skip
    p.add_argument(
        "--start", type=float, default=None, metavar="S", help="window start, s from the record start"
    )
    p.add_argument("--end", type=float, default=None, metavar="S", help="window end, s")
    p.add_argument(
        "--seat",
        action="store_true",
        help="the channels are at a person's seat surface (or standing floor): assess the Annex B health "
        "zone and call A(8) an exposure (also assumed when every channel's name or description names a seat)",
    )
    p.add_argument("--tau", type=float, default=1.0, metavar="S", help="MTVV integration time (default 1 s)")
    add_json_flag(p)
    p.set_defaults(func=cmd_comfort)


def axis_channels(rec, text: str | None) -> dict[str, str]:
    """{axis: channel name} from ``X=CH,...`` or from the channels' axes; errors name ``--axes``."""
    if text:
        out = {}
        for part in text.split(","):
            axis, sep, ch = part.partition("=")
            axis = axis.strip().upper()
            if not sep or axis not in ("X", "Y", "Z") or not ch.strip():
                raise HarvibError(
                    f"--axes {part!r}: expected AXIS=CHANNEL with AXIS one of X, Y, Z, e.g. Z=CH3"
                )
            out[axis] = rec.channel(ch.strip()).name
        return out
    out = {c.axis: c.name for c in rec.channels if c.axis in ("X", "Y", "Z")}
    for axis in ("X", "Y", "Z"):  # an axis with two channels is ambiguous: the user names one
        if sum(c.axis == axis for c in rec.channels) > 1:
            raise HarvibError(
                f"{rec.source_path}: several channels on axis {axis}; name one with --axes {axis}=CH"
            )
    if not out:
        raise HarvibError(
            f"{rec.source_path}: no channel carries an X, Y or Z axis; name them with --axes X=CH,Z=CH"
        )
    return out


def cmd_comfort(args) -> int:
    from harvib.cli.common import open_store, pick_recording
    from toolkit.comfort import comfort_metrics, is_seat_label, seat_declared_over
    from toolkit.signals import window_slice
    from toolkit.timeseries import Signal

    store = open_store(args.store)
    name, rec = pick_recording(store, args.recording)
    chosen = axis_channels(rec, args.axes)
    sl = window_slice(rec.n_samples, rec.fs, args.start, args.end)
    notes, axes = [], {}
    for axis, ch_name in chosen.items():
        ch = rec.channel(ch_name)
        sig = Signal.from_channel(ch, fs_hz=rec.fs, where=f"{args.store}: recording {name!r}").in_si()
        axes[axis] = sig.data[sl]
        if sig.unit_note:
            notes.append(sig.unit_note)
    seat = args.seat or all(
        is_seat_label(rec.channel(c).name, rec.channel(c).description) for c in chosen.values()
    )
    if args.seat and (note := seat_declared_over(store.recording_metadata(name).point, "--seat")):
        notes.append(note)
    try:
        res = comfort_metrics(
            axes, rec.fs, posture=args.posture, exposure_h=args.duration_h, tau_s=args.tau, seat=seat
        )
    except HarvibError as exc:  # the library names exposure_h / tau_s: say which flag
        raise HarvibError(
            str(exc).replace("exposure_h=", "--duration-h ").replace("tau_s=", "--tau ")
        ) from None
    payload = {"recording": name, "channels": chosen, "start_s": sl.start / rec.fs, **res.to_dict()}
    payload["warnings"] = notes + payload["warnings"]
    rows = [[a, r.weighting, r.k_comfort, r.k_health, r.aw_m_s2, r.crest, r.mtvv_m_s2, r.vdv_m_s175,
             r.mtvv_ratio, r.vdv_ratio] for a, r in res.axes.items()]  # fmt: skip
    text = (f"{name}: ISO 2631-1 {args.posture}, {res.where}, {res.duration_s:g} s at {rec.fs:g} Hz "
            f"({', '.join(f'{a}={c}' for a, c in chosen.items())})\n")  # fmt: skip
    text += format_table(rows, ["axis", "weighting", "k", "k (A(8))", "a_w (m/s²)", "crest", "MTVV (m/s²)",
                                "VDV (m/s^1.75)", "MTVV/a_w", "VDV/(a_w T^1/4)"])  # fmt: skip
    text += (f"\na_v = {res.av_m_s2:.4g} m/s² ({' / '.join(res.comfort)}, Annex C)"
             f"\nA(8) = {res.a8_m_s2:.4g} m/s² for {res.exposure_h:g} h (axis {res.a8_axis}): {res.a8_status} "
             f"(2002/44/EC: action 0.5, limit 1.15 m/s²)"
             f"\ndaily VDV = {res.vdv_daily_m_s175:.4g} m/s^1.75 (axis {res.vdv_daily_axis}): {res.vdv_status} "
             f"(action 9.1, limit 21 m/s^1.75)"
             f"\n{res.health_text}")  # fmt: skip
    text += "".join(f"\nnote: {w}" for w in payload["warnings"])
    emit(args, payload, text)
    return 0
