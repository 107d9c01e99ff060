"""Progress of long work as log lines: items done of total, rate and time left.

A :class:`Progress` counts items (batches, questions, render tasks) and hands a line such as
``align epoch 1/2: 120/250 batches, 0.71 batch/s, 3 min left`` to the ``log`` callable it is
given (a stage passes its Prefect run logger's ``info``, so the line lands in the terminal
and in the flow run's logs), at most once every ``every_s`` seconds (30 s by default), plus a
final line (``... 250/250 batches in 5 min 51 s, 0.71 batch/s``) when the total is reached
or the reporter is closed. Whole lines only, never a carriage return: a CI log stays one
line a report. Nothing here imports Prefect; the library code uses it freely.

The rate is the mean since the reporter started (steady under uneven items); the clock is
``time.monotonic`` unless one is injected (the tests).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

EVERY_S = 30.0      # seconds between two progress lines of one reporter


def plural(unit: str) -> str:
    """``batch`` -> ``batches``, ``task`` -> ``tasks``."""
    return unit + ("es" if unit.endswith(("s", "x", "sh", "tch")) else "s")


def duration(seconds: float) -> str:
    """``45 s``, ``3 min``, ``1 h 20 min`` (time left: minutes rounded up past a minute)."""
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{math.ceil(seconds)} s"
    minutes = math.ceil(seconds / 60)
    if minutes < 60:
        return f"{minutes} min"
    return f"{minutes // 60} h {minutes % 60} min"


def elapsed(seconds: float) -> str:
    """``45 s``, ``5 min 51 s``, ``1 h 20 min`` (time taken)."""
    seconds = round(max(0.0, seconds))
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60} min"


def rate_text(rate: float, unit: str) -> str:
    """``12.3 batch/s``, ``0.71 batch/s``, or per minute below 0.1 a second (``1.5 task/min``)."""
    if rate >= 10:
        return f"{rate:.1f} {unit}/s"
    if rate >= 0.1:
        return f"{rate:.2f} {unit}/s"
    return f"{rate * 60:.2f} {unit}/min"


class Progress:
    """Report ``total`` items of work named ``what`` through ``log``, throttled to ``every_s``.

    ``update(n)`` counts ``n`` more items, ``reached(done)`` sets the count (a callback that
    gets "done of total", such as :func:`pipeline.distributed.fan_out.fan_out`'s
    ``progress``), ``close()`` logs the final line if the total was not reached (idempotent;
    reaching the total closes).
    Also a context manager that closes on exit.
    """

    def __init__(self, total: int, what: str, log: Callable[[str], None], *, unit: str = "item",
                 every_s: float = EVERY_S, final: bool = True, clock: Callable[[], float] = time.monotonic):
        self.total = max(0, int(total))
        self.what = what
        self.unit = unit
        self.every_s = every_s
        self.final = final
        self.done = 0
        self._log = log
        self._clock = clock
        self._start = clock()
        self._last = self._start
        self._closed = False

    # ------------------------------------------------------------------ counting

    def update(self, n: int = 1) -> None:
        self.reached(self.done + n)

    def reached(self, done: int, total: int | None = None) -> None:
        """Set the count to ``done`` (and the total, when given: a callback's ``(done, total)``)."""
        if self._closed:
            return
        if total is not None:
            self.total = max(0, int(total))
        self.done = int(done)
        if self.total and self.done >= self.total:
            self.close()
            return
        now = self._clock()
        if now - self._last >= self.every_s:
            self._last = now
            self._log(self.line(now))

    def close(self) -> None:
        """The final line (done, time taken, mean rate), once; nothing if no item was done
        or the reporter was made with ``final=False`` (an inner count whose outer one reports)."""
        if self._closed:
            return
        self._closed = True
        if self.done and self.final:
            self._log(self.final_line(self._clock()))

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ the lines

    def rate(self, now: float) -> float:
        """Items a second, since the start."""
        spent = now - self._start
        return self.done / spent if spent > 0 else 0.0

    def seconds_left(self, now: float) -> float | None:
        rate = self.rate(now)
        return (self.total - self.done) / rate if rate > 0 and self.total else None

    def _head(self) -> str:
        counted = f"{self.done}/{self.total}" if self.total else f"{self.done}"
        return f"{self.what}: {counted} {plural(self.unit)}" if self.what else f"{counted} {plural(self.unit)}"

    def line(self, now: float) -> str:
        """``WHAT: DONE/TOTAL UNITs, RATE UNIT/s, T left``."""
        parts = [self._head()]
        if self.done:
            parts.append(rate_text(self.rate(now), self.unit))
        left = self.seconds_left(now)
        if left is not None:
            parts.append(f"{duration(left)} left")
        return ", ".join(parts)

    def final_line(self, now: float) -> str:
        """``WHAT: DONE/TOTAL UNITs in T, RATE UNIT/s``."""
        return f"{self._head()} in {elapsed(now - self._start)}, {rate_text(self.rate(now), self.unit)}"
