"""Progress of long work that shows in a terminal and in a log file alike.

On a terminal: a rich bar (title, bar, done/total, elapsed, a free-text field). Elsewhere (a pipe, a log
file, CI) rich draws nothing until the end, so ``Progress`` prints one plain line at the first update,
then at most every ``every_s`` seconds, and at the last: ``[title] 12/200 (6 %) 3m05s: <info>``.

``quiet_warp()`` keeps Warp's banner, its CUDA-driver notice and its per-module "load on device" lines out
of the user's output unless ``PRPD_VERBOSE=1`` (``prpd --verbose``); call it before Warp initialises.
"""

from __future__ import annotations

import os
import sys
import time
from typing import TextIO

VERBOSE_ENV = "PRPD_VERBOSE"
"""Set to 1 by ``prpd --verbose``; inherited by worker and node processes."""


def verbose() -> bool:
    return os.environ.get(VERBOSE_ENV) == "1"


def quiet_warp() -> None:
    """Silence Warp's initialisation and module-load messages unless verbose: Warp is initialised here with
    its native stderr closed (its one message there is the missing CUDA driver of a CPU machine; asking
    for an absent GPU still fails with prpd's own error), and at log level WARNING afterwards."""
    import warp as wp

    if verbose():
        wp.config.log_level = wp.LOG_INFO
        return
    wp.config.log_level = wp.LOG_ERROR
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
            wp.init()
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    wp.config.log_level = wp.LOG_WARNING


def _clock(seconds: float) -> str:
    m, s = divmod(int(seconds), 60)
    h, m = divmod(m, 60)
    return f"{h}h{m:02d}m{s:02d}s" if h else f"{m}m{s:02d}s"


class Progress:
    """``with Progress(title, total) as p: p.update(done, info)``; see the module docstring."""

    def __init__(self, title: str, total: int, every_s: float = 30.0, stream: TextIO | None = None,
                 terminal: bool | None = None, done: int = 0) -> None:
        self.title, self.total, self.every_s = title, max(int(total), 1), every_s
        self.stream = stream or sys.stdout
        self.terminal = self.stream.isatty() if terminal is None else terminal
        self.done, self.info = done, ""
        self._t0 = time.monotonic()
        self._last_line = -float("inf")
        self._rich = None

    def __enter__(self) -> Progress:
        if self.terminal:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn
            from rich.progress import Progress as RichProgress

            self._rich = RichProgress(TextColumn(f"[bold]{self.title}"), BarColumn(), MofNCompleteColumn(),
                                      TimeElapsedColumn(), TextColumn("{task.fields[info]}"),
                                      console=Console(file=self.stream))
            self._rich.__enter__()
            self._task = self._rich.add_task(self.title, total=self.total, completed=self.done, info="")
        return self

    def update(self, done: int, info: str = "") -> None:
        """Record progress; prints a line when one is due (not on a terminal)."""
        self.done, self.info = done, info
        if self._rich is not None:
            self._rich.update(self._task, completed=done, info=info)
            return
        now = time.monotonic()
        if now - self._last_line >= self.every_s or done >= self.total:
            self._last_line = now
            self.line()

    def line(self) -> None:
        pct = 100.0 * self.done / self.total
        text = f"[{self.title}] {self.done}/{self.total} ({pct:.0f} %) {_clock(time.monotonic() - self._t0)}"
        print(text + (f": {self.info}" if self.info else ""), file=self.stream, flush=True)

    def __exit__(self, *exc) -> None:
        if self._rich is not None:
            self._rich.__exit__(*exc)
        elif self.done < self.total:  # stopped early (target reached, interrupted): say where
            self.line()
