"""Helpers shared by the CLI command modules: opening the store, JSON/human output, option parsing, and
writing output files (parent folders created, OS faults as one message with exit code 2, never half-written)."""

from __future__ import annotations

import json
import numbers
import os
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from harvib.base.errors import HarvibError

# Library errors name API parameters (docs/architecture.md); the CLI says which flag that was.
API_FLAGS = {
    "start_s": "--start", "end_s": "--end", "fmin_hz": "--fmin", "fmax_hz": "--fmax", "n_sines": "--n-sines",
    "n_calls": "--n-calls", "n_initial_points": "--n-initial-points", "n_parallel": "--n-parallel",
    "points_per_dim": "--points-per-dim", "acq_func": "--acq-func", "road_method": "--road-method",
    "duration_s": "--duration", "max_n_calls": "--max-calls", "weights": "--weights",
    "parameter range": "--param", "max_bytes": "--max-bytes", "out_dir": "--out",
    "dof": "--dof", "out_path": "--out", "sim_path": "--sim", "bo_path": "--bo", "model_path": "--model",
    "sim_name": "--sim-name", "bo_name": "--bo-name", "fs_hz": "--fs",
    "tolerance_percent": "--tolerance",
}  # fmt: skip
_API_WORDS = re.compile(
    r"(?<![\w-])(" + "|".join(re.escape(k) for k in sorted(API_FLAGS, key=len, reverse=True)) + r")(?![\w-])"
)


# Numeric options (argparse dest) -> their range in toolkit.ranges.LIMITS; main() checks every one a command has
# before it runs, so that the CLI refuses what the API would refuse, with the flag's name.
OPTION_LIMITS = {
    "speed": "speed_m_s", "gq_n0": "gq_n0_m3", "fs": "fs_hz", "duration": "duration_s", "duration_h": "exposure_h",
    "tau": "tau_s", "start": "window_s", "end": "window_s", "resolution": "resolution_hz", "fmin": "frequency_hz",
    "fmax": "frequency_hz", "highpass": "frequency_hz", "seed": "seed", "n_sines": "n_sines",
    "track_correlation": "track_correlation", "confidence": "probability", "tolerance": "percent", "rms": "rms_m_s2",
    "port": "port",
}  # fmt: skip


def check_numeric_options(args) -> None:
    """Every numeric option given (not None) inside its physical range (``toolkit.ranges.LIMITS``)."""
    from toolkit.ranges import check_range

    for dest, key in OPTION_LIMITS.items():
        value = getattr(args, dest, None)
        if value is not None and not isinstance(value, str):
            check_range(key, value, "--" + dest.replace("_", "-"))


def in_cli_terms(message: str) -> str:
    """``message`` with the API parameter names it mentions replaced by the CLI's flags."""
    return _API_WORDS.sub(lambda m: API_FLAGS[m.group(1)], message)


# C0/C1 controls (ESC, BEL, CR, backspace ...), DEL and the bidirectional overrides: a file, recording or note
# text holding them could rewrite the terminal. Newline and tab are the only controls printed as they are.
_UNPRINTABLE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u200e\u200f\u202a-\u202e\u2066-\u2069]")


def printable(text: object) -> str:
    """``text`` for the terminal: every control character but newline and tab shown as its escape (``\\x1b``)."""
    return _UNPRINTABLE.sub(lambda m: m.group().encode("unicode_escape").decode("ascii"), str(text))


def say(text: str) -> None:
    """A note or warning on stderr, printable text only."""
    print(printable(text), file=sys.stderr, flush=True)


class OutputError(HarvibError):
    """An output file cannot be written (the message names it, the reason and what to do)."""


def _output_error(exc: OSError, path, option: str | None) -> OutputError:
    from harvib.base.files import describe_os_error

    text = describe_os_error(exc, path)
    return OutputError(f"{option} {text}" if option else text)


def prepare_output(path: str | os.PathLike, option: str | None = None) -> Path:
    """The output file ``path`` with its missing parent folders created; a folder, a name too long for the file
    system or a path through a file is an ``OutputError`` naming ``option`` (nothing is created then)."""
    import errno

    from harvib.base.files import ensure_parent

    out = Path(path)
    try:
        for part in out.parts:
            if len(os.fsencode(part)) > 240:  # 255 less the room of the hidden temporary's suffix
                raise OSError(errno.ENAMETOOLONG, os.strerror(errno.ENAMETOOLONG), os.fspath(out))
        if out.is_dir():
            raise OSError(errno.EISDIR, os.strerror(errno.EISDIR), os.fspath(out))
        ensure_parent(out)
    except OSError as exc:
        raise _output_error(exc, out, option) from None
    return out


def check_output(path: str | os.PathLike | None, option: str | None = None) -> None:
    """Before a long computation: ``path`` could be written (its nearest existing folder is a folder we may write
    to). Nothing is created; ``prepare_output`` at write time creates the missing folders."""
    import errno

    if path is None:
        return
    out = Path(os.path.abspath(path))
    if os.path.isdir(out):
        raise _output_error(OSError(errno.EISDIR, "", os.fspath(path)), path, option)
    folder = out.parent
    while not os.path.lexists(folder) and folder != folder.parent:
        folder = folder.parent
    if not os.path.isdir(folder):
        raise _output_error(OSError(errno.ENOTDIR, "", os.fspath(folder)), folder, option)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise _output_error(OSError(errno.EACCES, "", os.fspath(folder)), folder, option)


def write_output(path: str | os.PathLike, write: Callable[[Path], object], option: str | None = None) -> Path:
    """Write an output file through ``write(tmp)`` to a hidden temporary that replaces ``path`` only when whole
    (``harvib.base.files``); missing folders are created, OS faults become an ``OutputError``."""
    from harvib.base.files import replaced_atomically

    out = prepare_output(path, option)
    try:
        with replaced_atomically(out) as tmp:
            write(tmp)
    except OSError as exc:
        raise _output_error(exc, out, option) from None
    return out


def write_csv_output(frame, path: str | os.PathLike, option: str | None = None, **to_csv) -> Path:
    """A pandas table as CSV through :func:`write_output`, its text cells neutralised for spreadsheets."""
    from harvib.base.cells import spreadsheet_frame

    return write_output(path, lambda tmp: spreadsheet_frame(frame).to_csv(tmp, **to_csv), option)


def open_store(path: str):
    """The existing store at ``path`` (ingest.Store; a missing store is an error, never created)."""
    from ingest import Store

    return Store(path, create=False)


def pick_recording(store, name: str | None):
    """``(name, Recording)``: the named recording, or the store's only one when ``name`` is None."""
    if name is None:
        names = [r.name for r in store.list_recordings()]
        if len(names) != 1:
            raise HarvibError(
                f"{store.path}: holds {len(names)} recordings ({', '.join(names) or 'none'}); name one"
            )
        name = names[0]
    return name, store.read_recording(name)


def add_json_flag(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI units) on stdout")


def emit(args, payload: dict, human: str) -> None:
    """Print ``payload`` as JSON when ``--json`` was given, else the human-readable text."""
    if getattr(args, "json", False):
        from harvib.base.jsonable import jsonable

        # ensure_ascii: control characters arrive escaped; dumps, not dump: json.dump encodes in Python, dumps in C
        sys.stdout.write(json.dumps(jsonable(payload)) + "\n")  # (5x faster for `list` of 2000 recordings)
    else:
        print(printable(human))


def parse_assignments(items: list[str] | None, option: str) -> dict[str, float]:
    """Parse ``NAME=VALUE`` pairs (``--set k4=3000``); a malformed one names the option."""
    out: dict[str, float] = {}
    for item in items or []:
        for part in item.split(","):
            if not part:
                continue
            name, sep, value = part.partition("=")
            try:
                if not sep:
                    raise ValueError
                out[name.strip()] = float(value)
            except ValueError:
                raise HarvibError(f"{option} {part!r}: expected NAME=NUMBER, e.g. k4=3000") from None
    return out


def format_table(rows: list[list[Any]], header: list[str]) -> str:
    """A plain fixed-width text table (numbers with 4 significant digits)."""

    def cell(v: Any) -> str:
        if isinstance(v, numbers.Real) and not isinstance(v, numbers.Integral):
            return f"{v:.4g}"
        return str(v)

    text = [[cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in text)) if text else len(h) for i, h in enumerate(header)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in text]
    return "\n".join(lines)


def add_dask_option(parser, pieces: str = "the independent pieces") -> None:
    """``--dask SCHEDULER``: run ``pieces`` as Dask tasks (``toolkit.parallel``; needs ``harvib[dask]``)."""
    parser.add_argument(
        "--dask",
        default=None,
        metavar="SCHEDULER",
        help=f"run {pieces} as Dask tasks: local[:N] starts a local cluster of N worker processes "
        "(default 2), or a scheduler address such as tcp://host:8786; the store is read by "
        "path on the workers (needs pip install 'harvib[dask]')",
    )


def dask_scheduler(args):
    """The ``--dask`` value, checked here so a bad one is an error naming ``--dask`` before any work starts."""
    value = getattr(args, "dask", None)
    if value is None:
        return None
    from urllib.parse import urlsplit

    from toolkit.parallel import check_scheduler

    try:
        if "://" in value:
            try:
                urlsplit(value).port  # noqa: B018 - parses the port: tcp://host:notaport is refused here
            except ValueError:
                raise HarvibError(
                    f"--dask {value}: the port is not a number from 0 to 65535, e.g. tcp://host:8786"
                ) from None
        check_scheduler(value)
    except HarvibError as exc:
        raise HarvibError(str(exc).replace(f"dask={value!r}", f"--dask {value}")) from None
    return value
