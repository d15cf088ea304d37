"""The record store of a sweep: an append-only JSON-lines file of finished runs whose first
line is the configuration, so a rerun with the same file skips what is recorded."""
from __future__ import annotations

import json
import os
import sys
import time

from .. import __version__
from ..cli import CLIError


class Store:
    """Finished runs by key; with a path, every record is also appended (and synced) to it."""

    def __init__(self, path: str | None, config: dict):
        self.path, self.records = path, {}
        self.config = config
        if path is None:
            return
        if os.path.exists(path) and os.path.getsize(path) > 0:
            with open(path) as fh:
                lines = fh.read().splitlines()
            try:
                head = json.loads(lines[0])
            except (json.JSONDecodeError, IndexError):
                raise CLIError(f"--out {path!r} is not a basin record file (its first line is not JSON)") from None
            if head.get("basin_config") != config:
                raise CLIError(f"--out {path!r} holds runs of a different configuration "
                               f"({head.get('basin_config')}); use another file")
            for line in lines[1:]:
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a line cut by an interruption: that run is redone
                self.records[rec["key"]] = rec
        else:
            with open(path, "w") as fh:
                fh.write(json.dumps({"basin_config": config, "version": __version__}) + "\n")

    def add(self, rec: dict) -> None:
        self.records[rec["key"]] = rec
        if self.path is not None:
            with open(self.path, "a") as fh:
                fh.write(json.dumps(rec) + "\n")
                fh.flush()
                os.fsync(fh.fileno())


class Progress:
    """Runs done, rate and time left, on one terminal line."""

    def __init__(self, enabled: bool):
        self.enabled, self.done, self.t0 = enabled, 0, time.time()

    def tick(self, pending: int) -> None:
        self.done += 1
        if not self.enabled:
            return
        dt = time.time() - self.t0
        rate = self.done / dt if dt > 0 else 0.0
        left = pending / rate if rate > 0 else float("nan")
        sys.stderr.write(f"\r  runs done {self.done:5d}  {rate:5.2f} runs/s  about {left:6.0f} s left   ")
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write("\n")
