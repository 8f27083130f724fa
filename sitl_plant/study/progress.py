"""A progress line for batch runs on stderr: a bar on a terminal, every 10 % otherwise."""

from __future__ import annotations

import sys
import time


def progress(done: int, total: int, t0: float, label: str = "reproduce") -> None:
    el = time.time() - t0
    eta = el / max(done, 1) * (total - done)
    if sys.stderr.isatty():
        bar = "#" * int(30 * done / total)
        sys.stderr.write(f"\r{label} [{bar:<30}] {done}/{total}  {el:5.0f}s elapsed, ~{eta:4.0f}s left")
        sys.stderr.flush()
    elif done == total or done % max(total // 10, 1) == 0:
        sys.stderr.write(f"{label}: {done}/{total} runs, {el:.0f}s elapsed\n")
