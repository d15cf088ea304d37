"""A progress bar for the tools' long stages (tqdm)."""
from __future__ import annotations

import sys
from typing import Any


class _Quiet:
    """A stream for the bar that stops writing at the first failure (standard error closed,
    or on a full disk), so that a failing progress bar never ends the job it reports on."""

    def __init__(self, stream):
        self.stream, self.broken = stream, stream is None

    def write(self, text: str) -> int:
        if not self.broken:
            try:
                return self.stream.write(text)
            except (OSError, ValueError):       # closed (ValueError), full or gone (OSError)
                self.broken = True
        return len(text)

    def flush(self) -> None:
        if not self.broken:
            try:
                self.stream.flush()
            except (OSError, ValueError):
                self.broken = True

    def isatty(self) -> bool:
        try:
            return not self.broken and self.stream.isatty()
        except (OSError, ValueError):
            return False


class Progress:
    """Units done (runs, figures, ...) and the rate, by tqdm (tqdm.auto: a widget in
    notebooks), on standard error; with `total`, the share done.  On a terminal it updates
    often; in a log (CI, a file) every 5 s, so the log stays short and no tool is silent
    for longer.  The bar appears at
    `start()` or at the first unit done (so an early error stays one line)."""

    def __init__(self, enabled: bool, what: str = "runs", unit: str = "run", total: int | None = None):
        self.enabled, self.what, self.unit, self.total = enabled, what, unit, total
        self.bar: Any = None

    def start(self) -> None:
        if self.enabled and self.bar is None:
            from tqdm.auto import tqdm
            stream = _Quiet(sys.stderr)
            tty = stream.isatty()
            self.bar = tqdm(total=self.total, unit=self.unit, desc=self.what, file=stream,
                            mininterval=0.2 if tty else 5.0, ascii=not tty)

    def tick(self, pending: int = 0) -> None:
        """One unit done (`pending`: how many are still in flight; not shown)."""
        if not self.enabled:
            return
        self.start()
        self.bar.update(1)

    def count(self, total: int, what: str, unit: str) -> None:
        """Count `what` (unit `unit`) against `total` from now on, before the bar shows."""
        if self.bar is None:
            self.total, self.what, self.unit = total, what, unit

    def note(self, text: str) -> None:
        """Text after the counts (what else is done: a search's cells beside its runs), shown
        at the bar's own pace, so that a count that moves slowly is not a silent one."""
        if not self.enabled:
            return
        self.start()
        import time
        now = time.monotonic()
        due = now - getattr(self, "_noted", 0.0) >= self.bar.mininterval
        self.bar.set_postfix_str(text, refresh=due)
        if due:
            self._noted = now

    def total_to(self, total: int) -> None:
        """Count against `total` from now on (an estimate that sharpens as the work goes;
        never below what is done)."""
        if not self.enabled:
            self.total = total
            return
        self.start()
        total = max(int(total), int(self.bar.n))
        if total != self.bar.total:
            self.bar.total = total

    def advance_to(self, done: int) -> None:
        """`done` units in all (a share that only grows: a continuation's covered range)."""
        if not self.enabled:
            return
        self.start()
        if done > self.bar.n:
            self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def stage(tool: str, text: str) -> None:
    """A tool's stage, one line on standard error before a long quiet step (silent where
    standard error is closed or full)."""
    try:
        print(f"{tool}: {text}", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass
