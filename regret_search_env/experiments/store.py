"""The results directory of a bench: its files read, checked, repaired, locked and written.

What :func:`regret_search_env.experiments.bench.run_bench` keeps in ``DIR`` (the module
docstring of :mod:`~regret_search_env.experiments.bench` says what each file holds):

* ``runs.jsonl``: :func:`load_runs` / :func:`read_records` read it, every line checked
  (:func:`check_record`); :func:`repair_tail` sets aside a last line cut short by a killed
  bench; :func:`check_same_metrics` refuses records of one team with other metrics;
* ``config.json``: :func:`read_config` and :func:`check_config` refuse a directory of
  another configuration (:func:`describe_change` says what differs and how to continue),
  :func:`config_digest` names a configuration;
* ``bench.lock``: :class:`DirectoryLock`, one bench per directory;
* every output is written whole or not at all (:func:`write_atomic`), and an ``OSError``
  on these files becomes the one-line ``ValueError`` of ``out`` (:func:`io_errors`).
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import itertools
import json
import math
import os
import time
from collections import Counter
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from regret_search_env._validation import fail
from regret_search_env.experiments import fatigue
from regret_search_env.files import write_atomic

RUNS_FILE = "runs.jsonl"


CONFIG_FILE = "config.json"


LOCK_FILE = "bench.lock"


#: The fields every record of ``runs.jsonl`` has.
RECORD_FIELDS = ("scenario", "team", "seed", "metrics")


def config_digest(fingerprint: dict[str, Any]) -> str:
    """The short hash every run record carries: SHA-256 of the canonical JSON, 16 hex digits.

    Canonical: keys sorted, no spaces, after a JSON round trip (so a fingerprint and the
    ``config.json`` it was written to give the same digest).
    """
    canonical = json.dumps(jsonable(fingerprint), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


def load_runs(path: str | Path) -> list[dict[str, Any]]:
    """Read ``runs.jsonl``: every record, validated (:func:`check_record`), in file order.

    A last line without its newline (a bench killed while writing it) is not a record and
    is left out (:func:`.run_bench` sets it aside before appending). Any other line that is
    not a valid record raises a ``ValueError`` naming the file and the line; blank lines
    are skipped. Records of every configuration are returned (see their ``"config"``).
    """
    return [r for _, r in read_records(Path(path))]


def read_records(path: Path) -> list[tuple[int, dict[str, Any]]]:
    """``(line number, record)`` of every complete line of ``path`` (see :func:`load_runs`)."""
    if not path.exists():
        return []
    if not path.is_file():
        raise fail("runs.jsonl", str(path), f"a file of run records ({file_kind(path)})")
    lines = path.read_bytes().split(b"\n")[:-1]  # the part after the last newline: cut off
    records: list[tuple[int, dict[str, Any]]] = []
    errors: list[tuple[int, str]] = []
    for number, raw in enumerate(lines, start=1):
        if not raw.strip():
            continue
        where = f"{path} line {number}"
        try:
            text = raw.decode("utf-8")
            record = json.loads(text)
            check_record(record, where, text)
        except UnicodeDecodeError:
            errors.append((number, str(fail(where, _clip(raw), "UTF-8 text (a JSON record)"))))
        except json.JSONDecodeError as err:
            errors.append((number, str(fail(where, _clip(text), f"a JSON record ({err})"))))
        except ValueError as err:
            errors.append((number, str(err)))
        else:
            records.append((number, record))
    if errors:
        first = errors[0][1]
        more = [n for n, _ in errors[1:]]
        also = ""
        if more:
            shown = ", ".join(map(str, more[:5])) + (", ..." if len(more) > 5 else "")
            also = f" (also line{'s' if len(more) > 1 else ''} {shown})"
        raise ValueError(
            f"{first}{also}; fix or delete the malformed line(s) (their runs are then run "
            "again), or give a new --out"
        )
    return records


def check_record(record: Any, where: str, text: str | None = None) -> None:
    """Raise a ``ValueError`` (naming ``where``) unless ``record`` is a valid run record.

    A record is a JSON object with ``scenario`` and ``team`` (strings), ``seed`` (an integer
    >= 0) and ``metrics`` (a non-empty object of finite numbers); ``config`` if present is a
    string, ``series`` if present an object of equally long lists of finite numbers (or
    null). ``text`` is the line it was read from, shown when the record is not an object.
    """
    allowed = "a run record: a JSON object with " + ", ".join(RECORD_FIELDS)
    if not isinstance(record, dict):
        shown = _clip(text) if text is not None else type(record).__name__
        raise fail(where, shown, f"{allowed} (this is a JSON {_json_type(record)})")
    missing = [k for k in RECORD_FIELDS if k not in record]
    if missing:
        shown = _clip(text) if text is not None else sorted(record)
        raise fail(where, shown, f"{allowed} (missing: {', '.join(missing)})")
    for name in ("scenario", "team"):
        if not isinstance(record[name], str):
            raise fail(f"{where}: {name}", record[name], "a name (a string)")
    seed = record["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise fail(f"{where}: seed", seed, "an integer >= 0")
    metrics = record["metrics"]
    if not isinstance(metrics, dict) or not metrics:
        raise fail(f"{where}: metrics", _clip(json.dumps(metrics)), "a non-empty JSON object")
    for name, value in metrics.items():
        if not _finite(value):
            raise fail(f"{where}: metrics[{name!r}]", value, "a finite number")
    if "config" in record and not isinstance(record["config"], str):
        raise fail(f"{where}: config", record["config"], "a configuration digest (a string)")
    series = record.get("series")
    if series is not None:
        if not isinstance(series, dict) or set(series) < set(fatigue.SERIES):
            raise fail(
                f"{where}: series",
                _clip(json.dumps(series)),
                "an object of the lists " + ", ".join(fatigue.SERIES),
            )
        lengths = set()
        for name in fatigue.SERIES:
            values = series[name]
            if not isinstance(values, list) or not all(v is None or _finite(v) for v in values):
                raise fail(
                    f"{where}: series[{name!r}]",
                    _clip(json.dumps(values)),
                    "a list of finite numbers (or null)",
                )
            lengths.add(len(values))
        if len(lengths) > 1:
            raise fail(f"{where}: series", sorted(lengths), "lists of one length")


def repair_tail(path: str | Path) -> Path | None:
    """Set aside a last line cut short by a killed bench, so that appends stay parsable.

    When ``path`` does not end with a newline, the bytes after its last newline are written
    to ``<path>.fragment-<UTC time>`` (kept for inspection) and cut off ``path``. Returns
    the fragment's file, or None when there was nothing to repair.
    """
    path = Path(path)
    if not path.exists():
        return None
    with path.open("rb+") as f:
        size = f.seek(0, os.SEEK_END)
        if size == 0:
            return None
        f.seek(size - 1)
        if f.read(1) == b"\n":
            return None
        cut, stop = 0, size
        while stop > 0:  # the last newline, read backwards in blocks
            start = max(0, stop - 65536)
            f.seek(start)
            i = f.read(stop - start).rfind(b"\n")
            if i >= 0:
                cut = start + i + 1
                break
            stop = start
        f.seek(cut)
        fragment = f.read()
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        for attempt in itertools.count():
            suffix = "" if attempt == 0 else f"-{attempt}"
            aside = path.with_name(f"{path.name}.fragment-{stamp}{suffix}")
            try:
                with aside.open("xb") as keep:
                    keep.write(fragment)
                break
            except FileExistsError:
                continue
        f.truncate(cut)
    return aside


def check_same_metrics(
    path: Path, done: dict[tuple[str, str, int], dict[str, Any]], where: dict[Any, int]
) -> None:
    """Refuse records of one (scenario, team) that carry different metrics (naming lines)."""
    first: dict[tuple[str, str], tuple[int, set[str]]] = {}
    for key, r in done.items():
        names = set(r["metrics"])
        line, want = first.setdefault(key[:2], (where[key], names))
        if names != want:
            raise ValueError(
                f"{path} line {where[key]}: metrics = {sorted(names)} are not those of line "
                f"{line} ({sorted(want)}), a run of the same scenario and team; fix or "
                "delete the malformed line, or give a new --out"
            )


def read_config(out: Path) -> dict[str, Any] | None:
    """``config.json`` of ``out`` (None if there is none), refused if it is not one."""
    path = out / CONFIG_FILE
    if not path.exists():
        return None
    hint = "restore it, delete it (the runs' own fingerprints then decide), or give a new --out"
    if not path.is_file():
        raise fail("config.json", str(path), f"a file ({file_kind(path)}); {hint}")
    with io_errors(out):
        raw = path.read_bytes()
    try:
        stored = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise fail(
            "config.json",
            str(path),
            f"the configuration a bench wrote, a JSON object (it is not JSON: {err}); {hint}",
        ) from None
    if not isinstance(stored, dict):
        raise fail(
            "config.json",
            str(path),
            f"the configuration a bench wrote, a JSON object (it is a JSON "
            f"{_json_type(stored)}); {hint}",
        )
    return stored


def check_config(
    out: Path, fingerprint: dict[str, Any], digest: str, records: Sequence[dict[str, Any]]
) -> None:
    """Refuse a directory of another configuration; write ``config.json`` if it is missing.

    With ``config.json`` present it must equal ``fingerprint``. Without it, the records
    decide: any of another digest, or without one (their configuration is unknown), make
    the directory another bench's.
    """
    stored = read_config(out)
    if stored is not None:
        if stored != fingerprint:
            raise ValueError(describe_change(out, stored, fingerprint))
        return
    others = Counter(r.get("config") for r in records if r.get("config") != digest)
    if None in others:
        raise ValueError(
            f"out = {str(out)!r} holds {others[None]} runs of an unknown configuration: "
            f"their records carry no configuration digest (written by an older "
            f"regret-search bench) and {CONFIG_FILE} is missing; restore {CONFIG_FILE}, or "
            "give a new --out"
        )
    if others:
        raise ValueError(
            f"out = {str(out)!r} holds {sum(others.values())} runs of another configuration "
            f"(digest {', '.join(sorted(others))}; this bench's is {digest}) and its "
            f"{CONFIG_FILE}, which would say which, is missing: give a new --out, or rerun "
            "the bench that wrote them"
        )
    with io_errors(out):
        write_atomic(out / CONFIG_FILE, json.dumps(fingerprint, indent=2))


def describe_change(out: Path, stored: dict[str, Any], given: dict[str, Any]) -> str:
    """The refusal of a changed configuration: what differs, and how to continue that bench.

    ``stored`` is the directory's ``config.json``, ``given`` this bench's fingerprint. Where
    command-line flags can give the stored configuration back (ordering, teams, scenarios,
    regret preset or profile) the message names them; otherwise (another library version,
    other overrides, a retrained policy) only a new ``--out`` helps.
    """
    changed = sorted(k for k in set(stored) | set(given) if stored.get(k) != given.get(k))
    items: list[str] = []
    flags: list[str] = []
    by_flags = True  # whether command-line flags alone can give the stored configuration
    for key in changed:
        old, new = stored.get(key), given.get(key)
        detail = ""
        if key in ("ordering", "teams", "regret_preset", "library_version"):
            detail = f"{_brief(old)} there, {_brief(new)} here"
        if key == "ordering" and isinstance(old, str):
            flags.append(f"--ordering {old}")
        elif key == "teams" and isinstance(old, list):
            flags.append("--teams " + ",".join(map(str, old)))
        elif key == "scenarios" and isinstance(old, dict) and isinstance(new, dict):
            if set(old) != set(new):
                detail = f"{','.join(old)} there, {','.join(new)} here"
                flags.append("--scenario " + ",".join(old))
            if any(old[s] != new[s] for s in set(old) & set(new)):
                by_flags = False  # their settings differ: overrides or another library
                detail = (detail + "; " if detail else "") + "their settings"
        elif key == "regret_preset" and old is not None:
            flags.append(f"--regret-preset {old}")
        elif key in ("regret_preset", "regret_params") and stored.get("regret_preset") is None:
            if not any(f.startswith("--regret-profile") for f in flags):
                flags.append(
                    "--regret-profile PROFILE.json (a profile with the parameters "
                    f"{json.dumps(stored.get('regret_params'))})"
                )
        elif key == "regret_params":
            if "regret_preset" not in changed:  # the same preset with other values
                by_flags = False
        else:
            by_flags = False  # versions, overrides, policies, garbage: no flag gives them back
        items.append(f"{key} ({detail})" if detail else key)
    head = (
        f"out = {str(out)!r} holds a bench of another configuration "
        f"(it differs in {', '.join(items)})"
    )
    if by_flags and flags:
        return f"{head}; to continue that bench, run it with {' '.join(flags)}; or give a new --out"
    return (
        f"{head}; it cannot be continued with these flags, library and policies (see "
        f"{out / CONFIG_FILE}): give a new --out"
    )


def prepare_directory(out: Path) -> None:
    """Create ``out`` (and its parents) or refuse it in one line: a file, or not creatable."""
    if out.exists() and not out.is_dir():
        raise fail("out", str(out), "a directory (it is a file)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise fail("out", str(out), "a directory (a part of its path is a file)") from None
    except OSError as err:
        raise fail("out", str(out), f"a directory that can be created ({err.strerror})") from None


@contextlib.contextmanager
def io_errors(out: Path) -> Iterator[None]:
    """Turn an ``OSError`` on the bench's files into the one-line ``ValueError`` of ``out``."""
    try:
        yield
    except OSError as err:
        what = f"{err.filename}: " if err.filename else ""
        raise fail(
            "out",
            str(out),
            f"a bench directory that can be read and written ({what}{err.strerror or err})",
        ) from None


class DirectoryLock:
    """An exclusive, non-blocking lock on ``out/bench.lock``, held while a bench runs.

    ``fcntl.flock`` (``msvcrt.locking`` on Windows): the system drops it when the process
    ends, by SIGKILL too, so a killed bench never leaves a stale lock. The file keeps the
    holder's process id, for the refusal's message.
    """

    def __init__(self, out: Path) -> None:
        self.out = out
        self.path = out / LOCK_FILE
        self.fd: int | None = None

    def __enter__(self) -> DirectoryLock:
        with io_errors(self.out):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            _lock(fd)
        except OSError as err:
            holder = _read_pid(self.path)
            os.close(fd)
            if err.errno in (errno.EAGAIN, errno.EWOULDBLOCK, errno.EACCES):
                raise fail(
                    "out",
                    str(self.out),
                    "a directory no other bench is writing to (another bench"
                    + (f", process {holder}," if holder else "")
                    + f" holds {self.path}): wait for it to finish, or give a new --out",
                ) from None
            raise fail(
                "out", str(self.out), f"a directory that can be locked ({err.strerror})"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        self.fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self.fd is not None:
            with contextlib.suppress(OSError):
                _unlock(self.fd)
            os.close(self.fd)
            self.fd = None


if os.name == "nt":  # pragma: no cover - Windows
    import msvcrt

    def _lock(fd: int) -> None:
        msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)

    def _unlock(fd: int) -> None:
        os.lseek(fd, 0, os.SEEK_SET)
        msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)

else:
    import fcntl

    def _lock(fd: int) -> None:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)

    def _unlock(fd: int) -> None:
        fcntl.flock(fd, fcntl.LOCK_UN)


def file_kind(path: Path) -> str:
    """What ``path`` is, when it is not the regular file it should be."""
    return "it is a directory" if path.is_dir() else "it is not a regular file"


def _read_pid(path: Path) -> int | None:
    try:
        return int(path.read_text().strip() or "x")
    except (OSError, ValueError):
        return None


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _json_type(value: Any) -> str:
    names = {list: "array", str: "string", int: "number", float: "number", bool: "boolean"}
    return "null" if value is None else names.get(type(value), type(value).__name__)


def _clip(text: str | bytes, limit: int = 60) -> str | bytes:
    return (
        text if len(text) <= limit else text[:limit] + ("..." if isinstance(text, str) else b"...")
    )


def _brief(value: Any) -> str:
    return ",".join(map(str, value)) if isinstance(value, list) else repr(value)


def jsonable(value: Any) -> Any:
    """``value`` as JSON gives it back (tuples as lists, anything else by its ``repr``)."""
    return json.loads(json.dumps(value, default=repr))
