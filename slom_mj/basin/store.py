"""The record store of a sweep: an append-only JSON-lines file of finished runs whose first
line is the configuration, so a rerun with the same file skips what is recorded.  Basin
sweeps store runs ("basin"); the design tool stores evaluations ("design") the same way."""
from __future__ import annotations

import hashlib
import json
import os
import sys
from typing import BinaryIO

from .. import __version__
from ..errors import ArgumentError, InputError


_LOCKED: set[int] = set()    # the descriptors of the stores this process holds open (locked)


def release_inherited() -> None:
    """In a worker forked from a sweep: let go of the stores' locks it inherited (each
    descriptor pointed at /dev/null, its number kept), so that a sweep killed outright
    leaves its store free at once, not when the last of its workers has gone."""
    for fd in list(_LOCKED):
        try:
            null = os.open(os.devnull, os.O_RDWR)
            os.dup2(null, fd)
            os.close(null)
        except OSError:
            pass
    _LOCKED.clear()


def _lock(fh) -> None:
    """An exclusive lock on the open store, held until it is closed (OSError when another
    process holds it).  POSIX flock; on Windows msvcrt's lock of the first byte."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        import msvcrt
        fh.seek(0)
        msvcrt.locking(fh.fileno(), msvcrt.LK_NBLCK, 1)  # type: ignore[attr-defined]
        return
    fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)


class Store:
    """Finished runs by key; with a path, every record is also appended (and synced) to it.

    The file is held under an exclusive lock while the store is open, so two sweeps cannot
    share it.  On opening an existing file: a torn last line (a kill in mid-write) is cut
    off and said; lines that are not records are skipped and said; a file of another
    configuration, or written by another version of slom_mj (unless `any_version`), is
    refused and left as it is."""

    def __init__(self, path: str | None, config: dict, any_version: bool = False, warn=None,
                 kind: str = "basin", valid=None):
        self.records: dict[str, dict] = {}
        self.path, self.config = path, config
        # a line is a record when it has a key and passes `valid` (basin: a converged flag)
        self.kind, self.valid = kind, valid or VALID["basin"]
        self.warn = warn or (lambda text: print(f"{kind}: warning: {text}", file=sys.stderr))
        self._fh: BinaryIO | None = None
        self._refused = False     # a write of a record failed (a full disk)
        if path is None:
            return
        try:
            fh = open(path, "a+b")
        except OSError as exc:
            raise ArgumentError("path", path, f"cannot open it ({exc.strerror})") from None
        try:
            _lock(fh)
        except OSError:
            fh.close()
            raise ArgumentError("path", path, "the store is in use by another sweep (it is locked); wait "
                                "for it or use another file") from None
        self._fh = fh
        _LOCKED.add(fh.fileno())
        try:
            fh.seek(0)
            data = fh.read()
            header = {f"{kind}_config": config, "version": __version__}
            if data and not _torn_header(data, header):
                self._load(data, any_version)
            else:
                fh.truncate(0)
                self._append(header)
        except BaseException:
            self.close()
            raise

    def _load(self, data: bytes, any_version: bool) -> None:
        path, fh = self.path, self._fh
        assert fh is not None
        complete = data.rfind(b"\n") + 1
        lines = data[:complete].split(b"\n")[:-1]
        head = _json_line(lines[0] if lines else data)
        kind = self.kind
        if not (isinstance(head, dict) and isinstance(head.get(f"{kind}_config"), dict)):
            raise ArgumentError("path", path, f"the file is not a {kind} record file (its first line is not "
                                f"a {kind} configuration)")
        if head[f"{kind}_config"] != self.config:
            raise ArgumentError("path", path, "the store holds runs of a different configuration "
                                f"({_differences(head[f'{kind}_config'], self.config)}); use another file")
        versions = {head.get("version")}
        records: dict[str, dict] = {}
        where: dict[str, int] = {}
        skipped = 0
        changed: list[str] = []      # the keys of the records whose checksum fails
        for n, line in enumerate(lines[1:], start=2):
            rec = _json_line(line)
            if not (isinstance(rec, dict) and isinstance(rec.get("key"), str) and self.valid(rec)):
                skipped += 1
                continue
            checked = _checked(rec)
            if checked is None:
                changed.append(rec["key"])
                continue
            rec = checked
            versions.add(rec.get("version"))
            old = records.get(rec["key"])
            if old is not None:   # one run recorded twice: the same outcome, or the file is not to be trusted
                if _outcome(old) != _outcome(rec):
                    raise ArgumentError("path", path, f"lines {where[rec['key']]} and {n} record one run with "
                                        f"different outcomes ({_differs(old, rec)}); the file was changed "
                                        "outside this tool: remove the wrong line or use another file")
                continue          # a repeat of the same outcome: the first is kept
            records[rec["key"]] = rec
            where[rec["key"]] = n
        other = sorted(str(v) for v in versions if v != __version__)
        if other and not any_version:
            raise ArgumentError("path", path, f"the store holds runs written by slom_mj {', '.join(other)} "
                                f"(this is {__version__}); use another file, or open it with any "
                                "version allowed (any_version, --any-version) to reuse them")
        self.records = records
        if not lines:            # the header alone, its newline not yet written
            fh.write(b"\n")
        elif complete < len(data):
            fh.truncate(complete)
            self.warn(f"{path}: cut off a torn last line ({len(data) - complete} bytes, a run "
                      "interrupted in mid-write; it is run again)")
        if skipped:
            self.warn(f"{path}: skipped {skipped} line(s) that are not run records")
        if changed:
            again = sum(k not in records for k in dict.fromkeys(changed))
            self.warn(f"{path}: skipped {len(changed)} record(s) whose checksum does not match their content "
                      "(changed outside this tool, or damaged): "
                      + (f"{again} run(s) made again" if again else "a later line records each of them again"))

    def _append(self, obj: dict) -> None:
        fh = self._fh
        assert fh is not None, "a store without a file appends nothing"
        try:
            fh.write((json.dumps(obj) + "\n").encode())
            fh.flush()
            os.fsync(fh.fileno())
        except OSError as exc:     # a full disk: say which store, and that what it holds is kept
            self._refused = True
            raise OSError(exc.errno, f"{exc.strerror or exc} while recording a run in the store, which keeps "
                          f"the {len(self.records)} recorded before it (the same command goes on from them once "
                          "there is room)", self.path) from None

    def add(self, rec: dict) -> None:
        """Write the record (with its checksum, `SUM`), then count it: an interrupt in between
        leaves the file with one more record than the count, never one fewer (what a message
        says is recorded is)."""
        if self._fh is not None:
            self._append({**rec, SUM: _digest(rec)})
        self.records[rec["key"]] = rec

    def missing(self, work) -> dict:
        """The items of `work` ((key, item) pairs) whose key is not recorded, by key (a key
        given twice is one item: one run)."""
        todo: dict = {}
        for k, item in work:
            if k not in self.records and k not in todo:
                todo[k] = item
        return todo

    def run_missing(self, work, fn, executor, on_record=None) -> int:
        """Run `fn` on `executor` for every item of `work` ((key, item) pairs) the store
        lacks; each record is added (and synced) as soon as it finishes, then passed to
        `on_record`.  What a sweep, a map, a study or a design search runs goes through
        here, so an interrupted one loses only the runs in flight.  Returns how many ran."""
        todo = self.missing(work)
        for rec in executor.map_unordered(fn, todo.values()):
            self.add(rec)
            if on_record is not None:
                on_record(rec)
        return len(todo)

    def close(self) -> None:
        if self._fh is not None:
            fh, self._fh = self._fh, None
            _LOCKED.discard(fh.fileno())
            try:
                fh.close()     # releases the lock
            except OSError:
                # the rest of a record a full disk refused (said where it was refused; the
                # next open cuts the torn line off): the file is closed all the same
                if not self._refused:
                    raise

    def __enter__(self) -> "Store":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


_NOT_OUTCOME = ("wall_s", "version")   # what two runs of one spec may differ in
SUM = "sum"     # a record's checksum in the file: its content's digest (`_digest`)


def _digest(rec: dict) -> str:
    """The digest of a record's content (every field but its checksum) as the file reads
    it back (its JSON: tuples as lists, keys as text), keys sorted."""
    body = json.loads(json.dumps({k: v for k, v in rec.items() if k != SUM}))
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()[:16]


SUMS_SINCE = (0, 8)     # the first version whose records carry their checksum


def _checked(rec: dict) -> dict | None:
    """A record read from a file without its checksum, or None where the checksum does not
    match its content (a line changed by hand, or damaged), or where it has none though its
    version writes one.  A record of an earlier version (opened with any_version) has
    none, and is taken as it is."""
    if SUM not in rec:
        return rec if _before_sums(rec.get("version")) else None
    body = {k: v for k, v in rec.items() if k != SUM}
    return body if rec[SUM] == _digest(body) else None


def _before_sums(version) -> bool:
    """Whether a record's version predates the checksums (SUMS_SINCE)."""
    try:
        major, minor = (int(part) for part in str(version).split(".")[:2])
    except ValueError:
        return False
    return (major, minor) < SUMS_SINCE


def _outcome(rec: dict) -> dict:
    return {k: v for k, v in rec.items() if k not in _NOT_OUTCOME}


def _differs(a: dict, b: dict) -> str:
    """The first field two records disagree on, in words."""
    for k in sorted(set(_outcome(a)) | set(_outcome(b))):
        if a.get(k) != b.get(k):
            return f"{k} {a.get(k)!r} and {b.get(k)!r}"
    return ""


def _torn_header(data: bytes, header: dict) -> bool:
    """The file holds only the start of this store's own header (a kill while writing it),
    at least as far as its first key: a shorter file (a lone "{") may be anyone's, and is
    refused as not a record file rather than overwritten."""
    text = (json.dumps(header) + "\n").encode()
    first_key = text[: text.index(b":") + 1]          # '{"basin_config":'
    return b"\n" not in data and len(data) >= len(first_key) and text.startswith(data)


def _json_line(line: bytes):
    try:
        return json.loads(line.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError):
        return None


def read_runs(path: str) -> list[dict]:
    """The run records of a store file (a basin sweep's, a survival study's, a design
    run's), read-only (a sweep may be writing it): each record's
    spec flattened into its columns (controller, engine, disturbance, height, ...).  The lines
    the tools themselves would not take are left out, as they leave them out: a torn last
    line, a line that is not a record of the file's kind (a basin or survival run without its
    survived flag, a design without its objective), a record whose checksum does not match
    its content, and a run recorded again (the first is kept)."""
    if not isinstance(path, (str, os.PathLike)):
        raise InputError(f"read_runs path={path!r}: give the store's file name")
    import stat
    try:
        mode = os.stat(path).st_mode
        if not stat.S_ISREG(mode):   # a fifo would block, a device read without end
            raise InputError(f"read_runs {str(path)!r}: not a regular file (a store is one)")
        with open(path, "rb") as fh:
            lines = fh.read().split(b"\n")
    except OSError as exc:
        raise InputError(f"read_runs {str(path)!r}: cannot read it ({exc.strerror})") from None
    head = _json_line(lines[0]) if lines else None
    kinds = [k[: -len("_config")] for k in head if k.endswith("_config")] if isinstance(head, dict) else []
    if not kinds:
        raise InputError(f"{path!r} is not a record file of a sweep (its first line is not a configuration)")
    valid = VALID.get(kinds[0], VALID["basin"])
    out: list[dict] = []
    seen: dict[str, tuple[int, dict]] = {}
    for n, line in enumerate(lines[1:], start=2):
        rec = _json_line(line)
        if not (isinstance(rec, dict) and isinstance(rec.get("key"), str) and valid(rec)):
            continue
        rec = _checked(rec)
        if rec is None:            # changed outside the tools: they run it again
            continue
        first = seen.get(rec["key"])
        if first is not None:      # one run recorded twice: kept once, or refused as the tools refuse it
            if _outcome(first[1]) != _outcome(rec):
                raise InputError(f"read_runs {str(path)!r}: lines {first[0]} and {n} record one run with different "
                                 f"outcomes ({_differs(first[1], rec)}); the file was changed outside the tools")
            continue
        seen[rec["key"]] = (n, rec)
        spec = rec.get("spec", {})
        spec = spec if isinstance(spec, dict) else {"spec": spec}
        out.append({**spec, **{k: v for k, v in rec.items() if k not in ("spec", "key")}})
    return out


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


# what makes a line a record, by the store's kind (the tools' own rule: Store's `valid`)
VALID = {"basin": lambda rec: isinstance(rec.get("survived"), bool),
         "robust": lambda rec: isinstance(rec.get("survived"), bool),
         "design": lambda rec: _number(rec.get("objective"))}


def _differences(stored: dict, wanted: dict) -> str:
    """The fields where a store's configuration and the one asked for differ, each as
    'name: stored X, asked Y' (a field only one of them has: '(absent)')."""
    parts = []
    for name in sorted(set(stored) | set(wanted), key=str):
        a, b = stored.get(name, "(absent)"), wanted.get(name, "(absent)")
        if a != b:
            parts.append(f"{name}: stored {a!r}, asked {b!r}")
    return "; ".join(parts)
