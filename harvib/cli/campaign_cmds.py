"""``harvib export`` and ``harvib stats --all``: a whole field day at once (thin: ingest/toolkit do the work)."""

from __future__ import annotations

import sys

from harvib.base.errors import HarvibError
from harvib.cli.common import (
    add_json_flag,
    check_output,
    dask_scheduler,
    emit,
    format_table,
    prepare_output,
    printable,
    write_csv_output,
)

EXPORT_FORMATS = ("csv", "xlsx", "mat", "parquet")  # ingest.export.FORMATS (not imported at start-up)
SUMMARY_STATS = ("rms", "max", "min", "peak_to_peak", "crest_factor", "kurtosis")


def register(sub) -> None:
    p = sub.add_parser("export", help="write recordings with units and metadata as csv, xlsx, mat or parquet")
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recordings", nargs="*", metavar="REC", help="recordings to export (default: all)")
    p.add_argument("--format", required=True, choices=EXPORT_FORMATS, dest="file_format")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the files (created if missing)")
    add_json_flag(p)
    p.set_defaults(func=cmd_export)


def progress_bar(args, what: str = "read", unit: str = "recording"):
    """A ``progress(i, n, name)`` callback drawing a tqdm bar on stderr, shown only on a terminal and only
    once the work has taken a second (``delay``); None with ``--json``."""
    if getattr(args, "json", False):
        return None
    from tqdm import tqdm

    bar = None

    def show(i: int, n: int, name: str) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=n, desc=what, unit=unit, file=sys.stderr, disable=None, delay=1.0, leave=False)
        bar.set_postfix_str(printable(name)[:40], refresh=False)
        bar.update(1)
        if i >= n:
            bar.close()

    return show


def cmd_export(args) -> int:
    from ingest.export import export_recordings

    files = export_recordings(args.store, args.recordings or None, file_format=args.file_format, out_dir=args.out,
                              progress=progress_bar(args))  # fmt: skip
    n = len({f.recording for f in files if f.recording})
    text = f"{n} recording(s) exported as {args.file_format} to {args.out}:\n" + "\n".join(
        f"  {f.path}" for f in files
    )
    emit(args, {"format": args.file_format, "out": args.out, "files": [f.to_json() for f in files]}, text)
    return 0


def cmd_stats_all(args, conditioning: dict) -> int:
    """``harvib stats STORE --all``: one row per recording × channel with the metadata columns."""
    import math

    from toolkit.campaign import campaign_rows, campaign_stats, records, table

    if args.recording is not None:
        raise HarvibError(f"--all takes every recording; leave out the recording name {args.recording!r}")
    names, lacking = _with_channel(args.store, args.channel)
    scheduler = dask_scheduler(args)
    check_output(args.csv, "--csv")
    frame = None
    if scheduler is not None:
        from toolkit.parallel import mapper

        frame = campaign_stats(
            args.store, names=names, channel=args.channel, mapper=mapper(scheduler), **conditioning
        )
    else:  # rows without pandas (its import is a third of the command); a table only for --csv
        got = campaign_rows(args.store, names=names, channel=args.channel, progress=progress_bar(args, "stats"),
                            **conditioning)  # fmt: skip
        frame = table(got) if args.csv else None
        rows = records(got)
    if frame is not None:
        rows = frame.to_dict(orient="records")
    payload = {"store": args.store, "n_recordings": len({r["recording"] for r in rows}), "rows": rows,
               "skipped": lacking}  # fmt: skip
    if args.csv:
        write_csv_output(frame, args.csv, "--csv", index=False)
        payload["csv"] = args.csv

    def cell(v):
        return "" if v is None or (isinstance(v, float) and math.isnan(v)) else v

    cols = ["recording", "channel", "unit", *SUMMARY_STATS, "point", "speed_m_s", "field", "condition"]
    rows = [[cell(r.get(c)) for c in cols] for r in payload["rows"]]
    text = (f"{payload['n_recordings']} recording(s), {len(rows)} row(s) (kurtosis: Pearson, normal = 3)\n"
            + format_table(rows, cols))  # fmt: skip
    if lacking:
        text += "\nnot in the table:\n" + "\n".join(f"  {r['recording']}: {r['reason']}" for r in lacking)
    if args.csv:
        text += f"\nwritten to {args.csv}"
    emit(args, payload, text)
    return 0


def _with_channel(store_path: str, channel: str | None) -> tuple[list[str] | None, list[dict]]:
    """(recordings that have ``channel`` by name or as the only one on that axis, the others with why);
    (None, []) without a channel: every recording. A recording without it is named, the table goes on."""
    from harvib.cli.common import open_store

    if not channel:
        return None, []
    names, lacking = [], []
    for info in open_store(store_path).list_recordings():
        labels = [dict(c) for c in info.channel_labels] or [{"name": n, "axis": ""} for n in info.channels]
        on_axis = [c for c in labels if c.get("axis") and c["axis"] == channel.upper()]
        if any(c["name"] == channel for c in labels) or len(on_axis) == 1:
            names.append(info.name)
        else:
            lacking.append(
                {
                    "recording": info.name,
                    "reason": f"no channel {channel!r} (channels: "
                    f"{', '.join(c['name'] + (' (' + c['axis'] + ')' if c.get('axis') else '') for c in labels)})",
                }
            )
    return names, lacking


def cmd_campaign_report(args) -> int:
    """``harvib report STORE --campaign --model MODEL --out day.pdf``: the day's report."""
    from reports.campaign_report import build_campaign_report

    if args.recording is not None:
        raise HarvibError(f"--campaign reports every run; leave out the recording name {args.recording!r}")
    if not args.model:
        raise HarvibError("--campaign needs --model MODEL.toml (each run is compared with it)")
    given = [o for o, v in (("--sim", args.sim), ("--bo", args.bo)) if v]
    if given:
        raise HarvibError(
            f"--campaign simulates each run itself; {' and '.join(given)} belong to a one-run report"
        )
    prepare_output(args.out, "--out")
    summary = build_campaign_report(args.store, model_path=args.model, out_path=args.out, channel=args.channel,
                                    tolerance_percent=args.tolerance, progress=progress_bar(args))  # fmt: skip
    payload = summary.to_dict()
    from reports.campaign_report import unsafe_pool_note

    rows = [[r["label"], r["metadata"].get("point", ""), r["metadata"].get("speed_m_s", ""), r["rms_m_s2"],
             r.get("iso_class", ""), r.get("rms_error_percent", ""),
             (r["verdict"] + (" (unsafe)" if r["verdict_unsafe"] else "")) if r["verdict"] else "not compared"]
            for r in payload["runs"]]  # fmt: skip
    cv = summary.campaign_verdict
    unsafe = unsafe_pool_note(summary.runs)
    head = (
        cv.summary() + "\n" + cv.power_words + (f"\n{unsafe}" if unsafe else "")
        if cv is not None
        else "Campaign verdict: none - no run could be compared"
    )
    text = (head + "\n"
            + f"wrote {summary.path}: {summary.pages} pages, {len(summary.runs)} runs, {len(summary.figures)} figures\n"
            + format_table(rows, ["run", "point", "speed (m/s)", f"RMS {summary.channel} (m/s²)", "class",
                                  "RMS error (%)", "verdict"]))  # fmt: skip
    emit(args, payload, text)
    return 0
