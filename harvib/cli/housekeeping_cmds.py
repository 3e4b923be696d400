"""``harvib meta``, ``rename``, ``relabel``, ``delete``, ``compact``: fix a stored recording afterwards.

Each change is one atomic commit of the store's index and is recorded in its history (docs/store.md).
"""

from __future__ import annotations

import sys

from harvib.base.errors import HarvibError
from harvib.cli.common import add_json_flag, emit, format_table, open_store


def register(sub) -> None:
    p = sub.add_parser("meta", help="show or change a recording's run metadata (point, speed, field, ...)")
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording", metavar="REC")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        dest="changes",
        help="repeatable: point=frame:3.5:0, speed_m_s=0.58, field=..., condition=..., notes=..., any "
        "other key; unit.Z=g, axis.1-03=Z, sensitivity.Z=10.2 per channel; KEY= unsets",
    )
    p.add_argument("--history", action="store_true", help="also print the history of changes")
    add_json_flag(p)
    p.set_defaults(func=cmd_meta)

    p = sub.add_parser("rename", help="rename a stored recording")
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording", metavar="REC")
    p.add_argument("new", metavar="NEW")
    add_json_flag(p)
    p.set_defaults(func=cmd_rename)

    p = sub.add_parser(
        "relabel", help="rename a channel of a stored recording, or set its axis, unit, sensitivity"
    )
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording", metavar="REC")
    p.add_argument(
        "--channel", required=True, metavar="OLD", help="the channel's name (or its axis, if unique)"
    )
    p.add_argument("--name", default=None, metavar="NEW")
    p.add_argument(
        "--axis", default=None, choices=["X", "Y", "Z", "none"], help="sensor axis ('none' clears it)"
    )
    p.add_argument("--unit", default=None, metavar="U", help="e.g. m/s², g")
    p.add_argument(
        "--sensitivity", default=None, metavar="S", help="sensor sensitivity as stated (e.g. mV per unit)"
    )
    add_json_flag(p)
    p.set_defaults(func=cmd_relabel)

    p = sub.add_parser("delete", help="delete a stored recording (asks first)")
    p.add_argument("store", metavar="STORE.h5")
    p.add_argument("recording", metavar="REC")
    p.add_argument("--yes", action="store_true", help="do not ask (required when not on a terminal)")
    add_json_flag(p)
    p.set_defaults(func=cmd_delete)

    p = sub.add_parser(
        "compact",
        help="give back the space deleted recordings left inside the store file; give long recordings "
        "stored before overviews existed one (docs/store.md)",
    )
    p.add_argument("store", metavar="STORE.h5")
    add_json_flag(p)
    p.set_defaults(func=cmd_compact)


def cmd_meta(args) -> int:
    from ingest.meta_keys import check_near_misses
    from ingest.metadata import parse_assignments

    store = open_store(args.store)
    changes = parse_assignments(args.changes, "--set")
    check_near_misses(changes, "--set")
    if args.history and not changes and args.recording not in {i.name for i in store.list_recordings()}:
        gone = store.deleted_history(args.recording)
        if gone:  # a deleted recording's history is still in the store: show it
            emit(
                args,
                {"store": store.path, "recording": args.recording, "deleted": True, "history": gone},
                f"recording {args.recording!r} was deleted; its history:\n"
                + format_table(
                    [[h["time_utc"], h["field"], h["old"], h["new"]] for h in gone],
                    ["time (UTC)", "field", "old", "new"],
                ),
            )
            return 0
    n_before = len(store.metadata_history(args.recording))
    if changes:
        store.set_metadata(args.recording, **changes)
    info = _info(store, args.recording)
    history = store.metadata_history(args.recording)
    payload = {
        "store": store.path,
        "recording": args.recording,
        "metadata": info.metadata.to_json(),
        "channels": [dict(c) for c in info.channel_labels],
        "changes": history[n_before:],
    }
    if args.history or args.json:
        payload["history"] = history
    md = info.metadata
    rows = [[k, _cut(md.value(k))] for k in ("point", "speed_m_s", "field", "condition", "notes")]
    rows += [
        [_cut(k), _cut(v) if k != "quality" else _quality_summary(args.recording, v)]
        for k, v in md.extra.items()
    ]
    text = format_table(rows, ["key", "value"])
    text += "\n\n" + format_table(
        [
            [c["name"], c["unit"], c["axis"], "" if c["sensitivity"] is None else c["sensitivity"]]
            for c in info.channel_labels
        ],
        ["channel", "unit", "axis", "sensitivity"],
    )
    if args.history:
        text += "\n\nhistory:\n" + format_table(
            [[h["time_utc"], _cut(h["field"]), _cut(h["old"]), _cut(h["new"])] for h in history],
            ["time (UTC)", "field", "old", "new"],
        )
    emit(args, payload, text)
    return 0


CELL_CHARS = 120  # a longer value is cut in the text table (--json gives it whole)


def _cut(text: str) -> str:
    text = str(text)
    return (
        text if len(text) <= CELL_CHARS else f"{text[:CELL_CHARS]}… ({len(text)} characters; --json for all)"
    )


def _info(store, name: str):
    """The listing of recording ``name``; a damaged one is its problem as an error."""
    info = next((i for i in store.list_recordings() if i.name == name), None)
    if info is None:
        store.require_recording(name)  # names the recordings there
        raise HarvibError(f"{store.path}: no recording {name!r}")
    if info.problem:
        raise HarvibError(info.problem)
    return info


def _quality_summary(name: str, text: str) -> str:
    """The stored quality screen in one cell (the JSON is in --json; ``harvib quality`` shows the findings)."""
    from toolkit.quality import QualityReport

    report = QualityReport.from_metadata(name, text)
    if report is None:
        return text
    return (
        f"{report.count} finding(s){': ' + ', '.join(report.kinds) if report.count else ''} (harvib quality)"
    )


def cmd_rename(args) -> int:
    store = open_store(args.store)
    final = store.rename_recording(args.recording, args.new)
    emit(args, {"store": store.path, "old": args.recording, "new": final}, f"{args.recording} -> {final}")
    return 0


def cmd_relabel(args) -> int:
    labels = {
        k: v
        for k, v in (("name", args.name), ("unit", args.unit), ("sensitivity", args.sensitivity))
        if v is not None
    }
    if args.axis is not None:
        labels["axis"] = "" if args.axis == "none" else args.axis
    if not labels:
        raise HarvibError("relabel: give at least one of --name, --axis, --unit, --sensitivity")
    store = open_store(args.store)
    store.relabel_channel(args.recording, args.channel, **labels)
    info = _info(store, args.recording)
    emit(
        args,
        {
            "store": store.path,
            "recording": args.recording,
            "channels": [dict(c) for c in info.channel_labels],
        },
        format_table(
            [
                [c["name"], c["unit"], c["axis"], "" if c["sensitivity"] is None else c["sensitivity"]]
                for c in info.channel_labels
            ],
            ["channel", "unit", "axis", "sensitivity"],
        ),
    )
    return 0


def cmd_delete(args) -> int:
    store = open_store(args.store)
    store.require_recording(args.recording)  # a missing recording is named before asking
    if not args.yes:
        if not sys.stdin.isatty():
            raise HarvibError(
                f"delete {args.recording!r}: not on a terminal, so not asking; add --yes to delete it"
            )
        answer = input(f"delete recording {args.recording!r} from {store.path}? [y/N] ")
        if answer.strip().lower() not in ("y", "yes"):
            emit(args, {"store": store.path, "deleted": None}, "nothing deleted")
            return 1
    before = store.size_bytes()
    store.delete_recording(args.recording)
    after = store.size_bytes()
    for note in store.notes:
        print(f"harvib delete: {note}", file=sys.stderr)
    emit(
        args,
        {"store": store.path, "deleted": args.recording, "bytes_before": before, "bytes_after": after},
        f"deleted {args.recording!r}; the store takes {after / 1e6:.3g} MB (was {before / 1e6:.3g} MB)",
    )
    return 0


def cmd_compact(args) -> int:
    store = open_store(args.store)
    before, after = store.compact()
    for note in store.notes:
        print(f"harvib compact: {note}", file=sys.stderr)
    emit(
        args,
        {"store": store.path, "bytes_before": before, "bytes_after": after, "notes": store.notes},
        f"compacted {store.path}: {before / 1e6:.3g} MB -> {after / 1e6:.3g} MB",
    )
    return 0
