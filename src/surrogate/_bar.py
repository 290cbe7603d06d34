"""Progress of a long job, as its output wants it: a bar on a terminal, log lines elsewhere.

The dataset's rows, the fit's epochs and the process pool's jobs all report through `BarOrLines`.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from typing import Any

from tqdm.auto import tqdm

__all__ = ["BarOrLines"]


class BarOrLines:
    """Progress over `total` units: a tqdm bar on a terminal; elsewhere (a log file, CI, DVC) a log
    line at every `every` units, since a bar's carriage returns fill a log with one unreadable line.

    A line reads "DESC: DONE/TOTAL UNITs (PCT%), RATE UNITs/s, about S s left; DETAIL".

    Args:
        total: units of the whole job (> 0 for a line's share and time left).
        desc, unit: the bar's label and unit ("row", "epoch", ...).
        enabled: False shows nothing.
        lines: None decides by whether stderr is a terminal; True forces log lines, False the bar.
        every: units between log lines; None: a tenth of the total.
        logger: where the lines go.
        **bar: tqdm's own options (leave, smoothing, dynamic_ncols).
    """

    def __init__(
        self,
        total: int,
        desc: str,
        unit: str,
        *,
        enabled: bool = True,
        lines: bool | None = None,
        every: int | None = None,
        logger: logging.Logger | None = None,
        **bar: Any,
    ) -> None:
        self.total, self.desc, self.unit = int(total), desc, unit
        self.lines = enabled and ((not sys.stderr.isatty()) if lines is None else lines)
        self.every = max(1, every if every is not None else self.total // 10)
        self.log = logger or logging.getLogger(__name__)
        self.bar = tqdm(total=self.total, unit=unit, desc=desc, disable=not enabled or self.lines, **bar)
        self.done, self.start = 0, time.perf_counter()

    def update(self, n: int = 1, postfix: dict | None = None, detail: str = "") -> None:
        """n more units done; `postfix` for the bar, `detail` for the line (after a semicolon)."""
        before, self.done = self.done, self.done + n
        self.bar.update(n)
        if postfix:
            self.bar.set_postfix(postfix, refresh=False)
        if self.lines and (self.done // self.every > before // self.every or self.done >= self.total):
            self.log.info("%s", self.line(detail))

    def line(self, detail: str = "") -> str:
        """The log line for the work done so far."""
        elapsed = time.perf_counter() - self.start
        rate = self.done / max(elapsed, 1e-9)
        left = (self.total - self.done) / rate if rate > 0 else math.nan
        share = 100.0 * self.done / self.total if self.total > 0 else 100.0
        text = (
            f"{self.desc}: {self.done}/{self.total} {self.unit}s ({share:.0f}%), {rate:.3g} {self.unit}s/s, "
            f"about {left:.0f} s left"
        )
        return f"{text}; {detail}" if detail else text

    def close(self) -> None:
        self.bar.close()
