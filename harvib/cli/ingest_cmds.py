"""``harvib ingest`` (exports -> campaign store) and ``harvib list`` (what a store holds)."""

from __future__ import annotations

import contextlib
import glob
import os
import sys
import warnings as warnings_module

from harvib.base.errors import HarvibError
from harvib.cli.common import add_json_flag, emit, format_table, open_store, prepare_output, printable, say

EXPORT_EXTENSIONS = (".txt", ".asc", ".mat", ".uff", ".unv", ".csv")


def register(sub) -> None:
    p = sub.add_parser("ingest", help="read DHDAS/UFF/CSV exports into a campaign HDF5 store")
    p.add_argument("files", nargs="+", metavar="FILE", help="export files, folders or glob patterns")
    p.add_argument("--store", required=True, metavar="STORE.h5", help="campaign store (created when missing)")
    p.add_argument("--fs", type=float, default=None, metavar="HZ", help="sample rate for files without one")
    p.add_argument("--channels", default=None, metavar="X,Y,Z", help="names of the data columns, in order")
    p.add_argument(
        "--position", default=None, metavar="NAME", help="sensor position stored with each recording"
    )
    p.add_argument(
        "--meta",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="run metadata for every file, repeatable: point=frame:3.5:0, speed_m_s=0.58, field=..., "
        "condition=..., notes=..., any other key, and per channel unit.Z=g, axis.1-03=Z, "
        "sensitivity.Z=10.2, name.1-03=Z (over campaign.toml beside the exports)",
    )
    p.add_argument(
        "--keep-going",
        action="store_true",
        help="store every good file and list the refused ones (exit 1 when some were refused, "
        "2 when nothing could be stored)",
    )
    p.add_argument(
        "--max-bytes",
        default=None,
        metavar="SIZE",
        help="refuse a file whose decoded data would exceed SIZE (e.g. 512M, 4G; default: a quarter of "
        "the memory this process may use)",
    )
    p.add_argument(
        "--no-join",
        action="store_true",
        help="keep a recording exported in parts (same header, each part starting where the one "
        "before ends, in file-name order) as separate recordings instead of joining them",
    )
    p.add_argument(
        "--merge-channels",
        action="store_true",
        help="store one-file-per-channel exports of one test (run03_X/_Y/_Z.txt: same name apart from "
        "the channel, same fs, length and start) as one recording",
    )
    add_json_flag(p)
    p.set_defaults(func=cmd_ingest)

    p = sub.add_parser("list", help="list the recordings of a campaign store")
    p.add_argument("store", metavar="STORE.h5")
    add_json_flag(p)
    p.set_defaults(func=cmd_list)

    p = sub.add_parser(
        "check",
        help="verify every recording and run of a store (attributes, shapes, every chunk)",
        description="Read every recording and run of the store and report the damaged ones (exit 2 if any).",
    )
    p.add_argument("store", metavar="STORE.h5")
    add_json_flag(p)
    p.set_defaults(func=cmd_check)


def expand_inputs(items: list[str]) -> tuple[list[str], list[str]]:
    """Files named directly, the exports in a folder (recursively), and glob matches; sorted, no repeats.

    Returns (files, skipped): in a folder or a glob, files whose content is not an export (a README)
    are skipped; a file named directly is always read (and refused if it is not an export).
    """
    from ingest.sniff import looks_like_export

    out: list[str] = []
    skipped: list[str] = []
    for item in items:
        if os.path.isdir(item):
            found = [
                os.path.join(root, name)
                for root, dirs, names in os.walk(item)
                for name in names
                if name.lower().endswith(EXPORT_EXTENSIONS) and not name.startswith(".")
            ]
            exports = [p for p in sorted(found) if _empty(p) or looks_like_export(p)]
            skipped += [p for p in sorted(found) if p not in exports]
            if not exports:
                raise HarvibError(f"{item}: folder holds no export files ({', '.join(EXPORT_EXTENSIONS)})")
            out += exports
        elif os.path.exists(item):
            out.append(item)
        elif glob.has_magic(item):
            matches = sorted(p for p in glob.glob(item, recursive=True) if os.path.isfile(p))
            if not matches:
                raise HarvibError(f"{item}: no file matches this pattern")
            exports = [
                p
                for p in matches
                if (_empty(p) and p.lower().endswith(EXPORT_EXTENSIONS)) or looks_like_export(p)
            ]
            skipped += [p for p in matches if p not in exports]
            if not exports:
                raise HarvibError(f"{item}: none of the {len(matches)} matching files is an export")
            out += exports
        else:
            raise HarvibError(f"{item}: no such file or folder")
    seen: set[str] = set()
    unique = []
    for path in out:
        key = os.path.abspath(path)
        if key not in seen:
            seen.add(key)
            unique.append(path)
    return unique, skipped


def _empty(path: str) -> bool:
    """A zero-byte file: with an export's name it is a failed export (refused, so the exit code says so), not
    a README to skip."""
    try:
        return os.path.getsize(path) == 0
    except OSError:
        return False


def _roots(items: list[str]) -> tuple[str, ...]:
    """The folders named on the command line: a campaign.toml in one of them applies to its subfolders."""
    return tuple(os.path.abspath(i) for i in items if os.path.isdir(i))


class _Refused(Exception):
    """Some files were refused and ``--keep-going`` was not given: abort the batch."""


def cmd_ingest(args) -> int:
    from tqdm import tqdm

    from ingest import IngestError, IngestWarning, Store
    from ingest.metadata import parse_assignments

    _check_limits(args)
    meta = _checked_meta(parse_assignments(args.meta, "--meta"))
    files, skipped = expand_inputs(args.files)
    existed = os.path.exists(args.store)
    prepare_output(args.store, "--store")
    store = Store(args.store)
    bar = tqdm(
        files, desc="ingest", unit="file", file=sys.stderr, disable=len(files) < 2 or None, leave=False
    )
    try:
        # one batch: all good files or none; without --keep-going any refused file leaves the store as it was
        with store.batch() as batch, warnings_module.catch_warnings():
            warnings_module.simplefilter("ignore", IngestWarning)  # they are listed under the table
            run = IngestRun(batch, store, args.position, meta, args.channels, roots=_roots(args.files))
            _ingest_files(run, bar, args)
            if run.refused and not args.keep_going:
                raise _Refused
    except BaseException as exc:
        bar.close()
        for note in store.notes:
            say(f"harvib ingest: {note}")
        if not existed:  # do not leave behind the empty store (and lock file) this command created
            with contextlib.suppress(OSError, HarvibError):
                store.discard_if_empty()
        if isinstance(exc, _Refused):
            raise HarvibError(_refusal_text(run.refused, args.store)) from None
        if isinstance(exc, IngestError):
            text = (
                str(exc)
                .replace("(max_bytes)", "(--max-bytes)")
                .replace("smaller max_bytes", "smaller --max-bytes")
            )
            raise HarvibError(f"{text}; nothing was written to {args.store}") from None
        raise
    bar.close()
    quality = _screen_new(store, run)
    nothing = not run.payload
    if nothing and not existed:
        with contextlib.suppress(OSError, HarvibError):
            store.discard_if_empty()
    for note in store.notes:  # what the store cleaned up (a killed writer's temporary copy or lock)
        say(f"harvib ingest: {note}")
    payload = {
        "store": os.path.abspath(args.store),
        "recordings": run.payload,
        "refused": run.refused,
        "not_exports": skipped,
        "notes": run.notes,
        "cleanup": store.notes,
    }
    text = _ingest_text(run, skipped)
    if quality:
        text += "\n\nquality findings (stored with the recordings; docs/quality.md):\n" + "\n".join(quality)
    emit(args, payload, text)
    if run.refused:
        return 2 if nothing else 1
    return 0


def _screen_new(store, run: IngestRun) -> list[str]:
    """The quality screen of the newly stored recordings, stored with them (toolkit.quality, docs/quality.md);
    each payload row gets ``quality`` (count, kinds); returns a line per recording with findings."""
    from toolkit.quality import screen_store

    new = [p for p in run.payload if not p["skipped"]]
    if not new:
        return []
    reports = {r.recording: r for r in screen_store(store, [p["name"] for p in new], save=True)}
    lines = []
    for p in new:
        rep = reports[p["name"]]
        p["quality"] = {"count": rep.count, "kinds": rep.kinds}
        if rep.count:
            lines.append(
                f"  {p['name']}: {rep.count} finding(s): {', '.join(rep.kinds)} "
                f"(harvib quality {store.path} {p['name']})"
            )
    return lines


def _checked_meta(meta: dict[str, str]) -> dict[str, str]:
    """``--meta`` values checked before any file is read (an error names the key)."""
    from ingest.meta_keys import check_near_misses
    from ingest.metadata import check_changes

    check_near_misses(meta, "--meta")
    try:
        check_changes(meta)
    except HarvibError as exc:
        raise HarvibError(f"--meta {exc}") from None
    return meta


def _refusal_text(refused: list[dict], store: str) -> str:
    lines = "\n".join(f"  {r['path']}: {r['error']}" for r in refused)
    n = len(refused)
    return (
        f"{n} file{'s' if n > 1 else ''} refused, nothing was written to {store}:\n{lines}\n"
        "(fix or remove them, or use --keep-going to store the good files and list the refused ones)"
    )


def _check_limits(args) -> None:
    """``--fs`` inside the range the readers accept, ``--max-bytes`` a size (kept as bytes in args)."""
    from ingest import limits

    if args.fs is not None:
        try:
            limits.check_fs(args.fs, what="--fs")
        except HarvibError as exc:
            raise HarvibError(str(exc).removeprefix("<input>: ")) from None
    if args.max_bytes is not None:
        try:
            args.max_bytes = limits.parse_size(args.max_bytes)
        except ValueError:
            raise HarvibError(
                f"--max-bytes {args.max_bytes!r}: expected a size like 512M, 4G or 1000000"
            ) from None


def _ingest_files(run: IngestRun, paths, args) -> None:
    """Read every file and write it; with ``--merge-channels`` single-channel files wait until all are
    read and are then grouped (only they are held in memory), else the groups found become a hint."""
    from ingest import IngestError, read_file
    from ingest.join import joined, joined_name
    from ingest.merge import SourceSummary, group_channel_files

    def read_all():
        for path in paths:
            paths.set_postfix_str(printable(os.path.basename(path)))
            try:
                yield read_file(
                    path, fs=args.fs, channels=args.channels, max_bytes=getattr(args, "max_bytes", None)
                )
            except IngestError as exc:
                run.refuse(path, exc)

    single: list = []
    stream = ((rec, []) for rec in read_all()) if getattr(args, "no_join", False) else joined(read_all())
    for rec, parts in stream:
        if parts:  # a recording exported in parts: one recording, named without the part number
            run.write(rec, joined_name(parts))
            continue
        if args.merge_channels and len(rec.channels) == 1:
            single.append(rec)
            continue
        run.write(rec)
        if len(rec.channels) == 1:
            single.append(SourceSummary.of(rec))
    if args.merge_channels:
        run.write_grouped(single)
        return
    for group in group_channel_files(single).groups:
        names = ", ".join(os.path.basename(single[i].path) for i in group.indices)
        run.notes.append(
            f"{names} look like one test exported one file per channel: ingest them with "
            f"--merge-channels to store them as one recording {group.name!r}"
        )


class IngestRun:
    """The writes of one ``harvib ingest`` inside a store batch: their JSON rows and notes."""

    def __init__(
        self,
        batch,
        store,
        position: str | None,
        meta: dict[str, str] | None = None,
        channels: str | None = None,
        roots: tuple[str, ...] = (),
    ):
        from ingest.merge import SourceIndex

        self.roots = roots
        self.batch, self.position, self.meta, self.channels = batch, position, meta or {}, channels
        self.index = SourceIndex()
        self.stored_channels: dict[str, list[str]] = {}
        for info in store.list_recordings():
            self.index.add(info.name, info.source, info.sha256)
            self.stored_channels[info.name] = list(info.channels)
        self.store_path = store.path
        self.payload: list[dict] = []
        self.refused: list[dict] = []
        self.notes: list[str] = []

    def refuse(self, path: str, exc: Exception) -> None:
        self.refused.append({"path": os.path.abspath(path), "error": str(exc)})

    def write(self, rec, name: str | None = None) -> None:
        """Store one recording (a single file, or a merge) unless its source files are already stored;
        a file that cannot be stored is refused (``self.refused``)."""
        from ingest.campaign_file import campaign_match
        from ingest.join import join_note
        from ingest.metadata import apply_to_recording

        first = self._sources(rec)[0][0]
        holder = self.index.holder(rec)
        if holder is not None:
            if self.channels and self.stored_channels.get(holder, list(rec.channel_names)) != list(
                rec.channel_names
            ):
                have = ",".join(self.stored_channels[holder])
                self.refuse(
                    first,
                    HarvibError(
                        f"already stored as {holder!r} with channels {have}; --channels does not rename stored "
                        f"channels: use harvib relabel {self.store_path} {holder} --channel OLD --name NEW"
                    ),
                )
                return
            self._add(rec, holder, True, self._skip_message(rec, holder))
            return
        match = campaign_match(first, self.roots)  # a bad campaign.toml stops the whole ingest
        if match.unmatched:
            self.notes.append(
                f"{os.path.basename(first)}: matched no [[files]] rule of {match.toml_path} "
                "(only its [defaults] applied)"
            )
        changes = {**match.values, **self.meta}
        try:
            rec, metadata = apply_to_recording(rec, changes)
        except HarvibError as exc:
            self.refuse(first, exc)
            return
        result = self.batch.write_recording(rec, name, position=self.position, metadata=metadata)
        self.index.add(result.name, rec.source_path, rec.sha256)
        message = result.message
        if join_note(rec):
            taken = f" (name {name!r} was taken)" if name and result.name != name else ""
            message = (
                f"{self._files(rec)}: {len(self._sources(rec))} parts of one recording, joined and stored as "
                f"{result.name!r}{taken} (--no-join keeps them apart)"
            )
        elif len(self._sources(rec)) > 1:
            taken = f" (name {name!r} was taken)" if name and result.name != name else ""
            message = f"{self._files(rec)}: merged and stored as {result.name!r}{taken}"
        self._add(rec, result.name, result.skipped, message, metadata)

    def write_grouped(self, recs: list) -> None:
        """Merge the groups ``group_channel_files`` finds among single-channel ``recs``; write the rest alone."""
        from ingest.merge import group_channel_files, merge_recordings

        grouping = group_channel_files(recs)
        self.notes += grouping.notes
        first = {g.indices[0]: g for g in grouping.groups}
        for i in sorted([*first, *grouping.separate]):
            if i not in first:
                self.write(recs[i])
                continue
            members = [recs[k] for k in first[i].indices]
            merged = merge_recordings(members)
            stored = self.index.stored_parts(merged)
            if stored and self.index.holder(merged) is None:
                self._write_unmerged(members, stored, first[i].name)
            else:
                self.write(merged, first[i].name)

    def _write_unmerged(self, members: list, stored: dict[str, str], name: str) -> None:
        where = ", ".join(f"{os.path.basename(p)} as {n!r}" for p, n in stored.items())
        self.notes.append(
            f"{name}: not merged because some of its files are already stored on their own or in "
            f"another recording ({where}); delete those recordings first to store the merge"
        )
        for rec in members:
            self.write(rec)

    def _skip_message(self, rec, holder: str) -> str:
        extra = self.index.size_of(holder) - len(self._sources(rec))
        part = f", merged with {extra} other file{'s' if extra > 1 else ''}" if extra > 0 else ""
        return f"{self._files(rec)}: already in the store as {holder!r} (same SHA-256{part}); nothing written"

    @staticmethod
    def _sources(rec) -> list[tuple[str, str]]:
        from ingest.merge import split_sources

        return split_sources(rec.source_path, rec.sha256)

    def _files(self, rec) -> str:
        return ", ".join(os.path.basename(p) for p, _ in self._sources(rec))

    def _add(self, rec, name: str, skipped: bool, message: str, metadata=None) -> None:
        from ingest.join import join_note
        from ingest.merge import SOURCE_SEPARATOR

        sources = [{"path": os.path.abspath(p), "sha256": h} for p, h in self._sources(rec)]
        is_join = join_note(rec) is not None
        self.payload.append(
            {
                "name": name,
                "source": SOURCE_SEPARATOR.join(s["path"] for s in sources),
                "sources": sources,
                "merged": len(sources) > 1 and not is_join,
                "joined": is_join,
                "source_format": rec.source_format,
                "fs": rec.fs,
                "n": rec.n_samples,
                "duration": rec.duration_s,
                "channels": list(rec.channel_names),
                "start": rec.start_time.isoformat() if rec.start_time else "",
                "skipped": skipped,
                "message": message,
                "warnings": list(rec.warnings),
            }
        )
        if metadata is not None:
            self.payload[-1]["metadata"] = metadata.to_json()


def _ingest_text(run: IngestRun, not_exports: list[str]) -> str:
    """The human table of ``harvib ingest`` plus merged files, warnings, notes and skipped non-exports."""
    rows = []
    for p in run.payload:
        status = "skipped (already stored)" if p["skipped"] else "stored"
        if p["merged"] and not p["skipped"]:
            status += f" ({len(p['sources'])} files merged)"
        if p.get("joined") and not p["skipped"]:
            status += f" ({len(p['sources'])} parts joined)"
        rows.append(
            [
                p["name"],
                p["source_format"],
                f"{p['fs']:g}",
                f"{p['duration']:g}",
                ",".join(p["channels"]),
                status,
                len(p["warnings"]),
            ]
        )
    rows += [[os.path.basename(r["path"]), "", "", "", "", "refused", ""] for r in run.refused]
    text = format_table(rows, ["name", "format", "fs (Hz)", "duration (s)", "channels", "status", "warnings"])
    merged = [
        f"  {p['name']}: " + " + ".join(os.path.basename(s["path"]) for s in p["sources"])
        for p in run.payload
        if p["merged"] or p.get("joined")
    ]
    warnings = [
        w if p["merged"] else f"{os.path.basename(p['source'])}: {w}"
        for p in run.payload
        for w in p["warnings"]
    ]
    refused = [f"{os.path.basename(r['path'])}: {r['error']}" for r in run.refused]
    for title, lines in (
        ("merged or joined exports", merged),
        ("refused", refused),
        ("warnings", warnings),
        ("notes", run.notes),
    ):
        if lines:
            text += f"\n\n{title}:\n" + "\n".join(
                line if line.startswith("  ") else f"  {line}" for line in lines
            )
    if not_exports:
        text += "\n\nnot exports, skipped: " + ", ".join(os.path.basename(p) for p in not_exports)
    return text


def cmd_list(args) -> int:
    from harvib.cli.campaign_cmds import progress_bar
    from ingest.merge import split_sources
    from toolkit.quality import stored_report

    store = open_store(args.store)
    infos = store.list_recordings(
        progress=progress_bar(args, "list")
    )  # recordings the summary does not cover
    stale = store.stale_temporaries()
    sources = [split_sources(i.source, i.sha256) for i in infos]
    quality = [stored_report(i) for i in infos]
    if getattr(args, "json", False):  # the text table is not built for JSON (a third of a 2000-line list)
        human = ""
    else:
        human = _list_text(infos, sources, quality, stale)
    listing = [
        {
            **i.to_json(),
            "sources": [{"path": p, "sha256": h} for p, h in src],
            "quality_findings": None if q is None else q.count,
        }
        for i, src, q in zip(infos, sources, quality, strict=True)
    ]
    emit(args, {"recordings": listing, "stale": stale}, human)
    return 0


def _list_text(infos, sources, quality, stale) -> str:
    """The text table of ``harvib list``, with the damaged recordings and stale files below it."""
    rows = [
        [
            i.name,
            i.source_format,
            f"{i.fs:g}",
            i.n,
            f"{i.n / i.fs:g}",
            i.start,
            ",".join(i.channels),
            i.metadata.point or "-",
            i.metadata.value("speed_m_s") or "-",
            "-" if q is None else q.count,
            ", ".join(os.path.basename(p) for p, _ in src),
        ]
        if not i.problem
        else [i.name, "DAMAGED", "", "", "", "", "", "", "", "", "see below"]
        for i, src, q in zip(infos, sources, quality, strict=True)
    ]
    human = format_table(
        rows,
        [
            "name",
            "format",
            "fs (Hz)",
            "n",
            "duration (s)",
            "start",
            "channels",
            "point",
            "speed (m/s)",
            "findings",
            "source",
        ],
    )
    human = human if infos else "the store holds no recordings"
    damaged = [f"  {i.name}: {i.problem}" for i in infos if i.problem]
    if damaged:
        human += "\n\ndamaged recordings (harvib check STORE verifies every recording):\n" + "\n".join(
            damaged
        )
    if stale:
        human += "\n\nstale files:\n" + "\n".join(f"  {s}" for s in stale)
    return human


def cmd_check(args) -> int:
    from ingest.store.verify import check_store

    if not os.path.exists(args.store):
        raise HarvibError(f"{args.store}: no such store")
    report = check_store(
        os.path.abspath(args.store), allow_external=os.environ.get("HARVIB_ALLOW_EXTERNAL") == "1"
    )
    lines = [
        f"{'ok     ' if v == 'ok' else 'DAMAGED'}  {k}" + ("" if v == "ok" else f"\n         {v}")
        for k, v in report.results.items()
    ]
    bad = sum(v != "ok" for v in report.results.values())
    summary = f"{len(report.results) - bad} of {len(report.results)} recordings and runs are sound"
    emit(args, report.to_json(), "\n".join([*lines, summary]))
    return 0 if report.ok else 2
