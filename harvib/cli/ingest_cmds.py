"""``harvib ingest`` (exports -> campaign store) and ``harvib list`` (what a store holds)."""

from __future__ import annotations

import contextlib
import glob
import os
import sys
import warnings as warnings_module

from harvib.cli.common import add_json_flag, emit, format_table
from harvib.errors import HarvibError

EXPORT_EXTENSIONS = (".txt", ".asc", ".mat", ".uff", ".unv", ".csv")


def register(sub) -> None:
    p = sub.add_parser("ingest", help="read DHDAS/UFF/CSV exports into a campaign HDF5 store")
    p.add_argument("files", nargs="+", metavar="FILE", help="export files, folders or glob patterns")
    p.add_argument("--store", required=True, metavar="STORE.h5", help="campaign store (created when missing)")
    p.add_argument("--fs", type=float, default=None, metavar="HZ", help="sample rate for files without one")
    p.add_argument("--channels", default=None, metavar="X,Y,Z", help="names of the data columns, in order")
    p.add_argument("--position", default=None, metavar="NAME", help="sensor position stored with each recording")
    add_json_flag(p)
    p.set_defaults(func=cmd_ingest)

    p = sub.add_parser("list", help="list the recordings of a campaign store")
    p.add_argument("store", metavar="STORE.h5")
    add_json_flag(p)
    p.set_defaults(func=cmd_list)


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
            exports = [p for p in sorted(found) if looks_like_export(p)]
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
            exports = [p for p in matches if looks_like_export(p)]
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


def cmd_ingest(args) -> int:
    from tqdm import tqdm

    from ingest import IngestError, IngestWarning, Store, read_file

    files, skipped = expand_inputs(args.files)
    existed = os.path.exists(args.store)
    store = Store(args.store)
    rows, payload = [], []
    bar = tqdm(files, desc="ingest", unit="file", file=sys.stderr, disable=len(files) < 2 or None, leave=False)
    try:
        # one batch: all files or none, a bad file leaves the store as it was
        with store.batch() as batch, warnings_module.catch_warnings():
            warnings_module.simplefilter("ignore", IngestWarning)  # they are listed under the table
            for path in bar:
                bar.set_postfix_str(os.path.basename(path))
                rec = read_file(path, fs=args.fs, channels=args.channels)
                result = batch.write_recording(rec, position=args.position)
                payload.append({
                    "name": result.name, "source": os.path.abspath(path), "source_format": rec.source_format,
                    "fs": rec.fs, "n": rec.n_samples, "duration": rec.duration_s, "channels": list(rec.channel_names),
                    "start": rec.start_time.isoformat() if rec.start_time else "", "skipped": result.skipped,
                    "message": result.message, "warnings": list(rec.warnings),
                })
                rows.append([
                    result.name, rec.source_format, f"{rec.fs:g}", f"{rec.duration_s:g}", ",".join(rec.channel_names),
                    "skipped (already stored)" if result.skipped else "stored", len(rec.warnings),
                ])
    except BaseException as exc:
        bar.close()
        if not existed:  # do not leave behind the empty store (and lock file) this command created
            with contextlib.suppress(OSError, HarvibError):
                store.discard_if_empty()
        if isinstance(exc, IngestError):
            raise HarvibError(f"{exc}; nothing was written to {args.store}") from None
        raise
    bar.close()
    warnings = [f"{os.path.basename(p['source'])}: {w}" for p in payload for w in p["warnings"]]
    human = format_table(rows, ["name", "format", "fs (Hz)", "duration (s)", "channels", "status", "warnings"])
    if warnings:
        human += "\n\nwarnings:\n" + "\n".join(f"  {w}" for w in warnings)
    if skipped:
        human += "\n\nnot exports, skipped: " + ", ".join(os.path.basename(p) for p in skipped)
    emit(args, {"store": os.path.abspath(args.store), "recordings": payload, "not_exports": skipped}, human)
    return 0


def cmd_list(args) -> int:
    from ingest import Store

    infos = Store(args.store, create=False).list_recordings()
    rows = [
        [i.name, i.source_format, f"{i.fs:g}", i.n, f"{i.n / i.fs:g}", i.start, ",".join(i.channels),
         os.path.basename(i.source)]
        for i in infos
    ]
    human = format_table(rows, ["name", "format", "fs (Hz)", "n", "duration (s)", "start", "channels", "source"])
    emit(args, {"recordings": [i.to_json() for i in infos]}, human if infos else "the store holds no recordings")
    return 0
