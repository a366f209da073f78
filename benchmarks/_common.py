"""Shared pieces of the benchmark scripts (not part of the package)."""
from __future__ import annotations

import os
import time


class CpuMonitor:
    """Share of the machine's CPU time used by *other* processes while the benchmark ran (Linux).

    A shared machine makes timings of threaded kernels noisy (a parallel loop waits for its slowest
    thread); this number says how much the run was disturbed (0 = alone on the machine).
    """

    def __init__(self):
        self.start = self._read()

    @staticmethod
    def _read():
        import resource
        try:
            with open("/proc/stat", encoding="ascii") as fh:
                v = [int(x) for x in fh.readline().split()[1:]]
            busy = (sum(v) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")
        except (OSError, ValueError):
            busy = None
        ru = resource.getrusage(resource.RUSAGE_SELF)
        return time.perf_counter(), busy, ru.ru_utime + ru.ru_stime

    def foreign_share(self):
        t1, b1, o1 = self._read()
        t0, b0, o0 = self.start
        if b0 is None or b1 is None or t1 <= t0:
            return None
        return max(0.0, ((b1 - b0) - (o1 - o0)) / ((t1 - t0) * (os.cpu_count() or 1)))


def least_disturbed(measure, tries: int, max_foreign: float) -> dict:
    """Call ``measure()`` (a dict with ``foreign_cpu_share``) until other processes took at most
    ``max_foreign`` of the CPU, at most ``tries`` times; return the least disturbed row with ``tries``."""
    best = None
    for attempt in range(1, tries + 1):
        row = measure()
        share = row["foreign_cpu_share"]
        if best is None or (share is not None and share < best["foreign_cpu_share"]):
            best = row
        if share is None or share <= max_foreign:
            break
    best["tries"] = attempt
    return best
