"""Timing shared by the benchmarks: round-robin medians on a shared machine."""

import statistics
import time


def interleaved(fns, repeat):
    """Median wall and CPU seconds of each callable, run round-robin so that
    all see the same load on a shared machine; and each one's last result."""
    wall = [[] for _ in fns]
    cpu = [[] for _ in fns]
    out = [None] * len(fns)
    for _ in range(repeat):
        for i, fn in enumerate(fns):
            t, c = time.perf_counter(), time.process_time()
            out[i] = fn()
            cpu[i].append(time.process_time() - c)
            wall[i].append(time.perf_counter() - t)
    med = statistics.median
    return [med(w) for w in wall], [med(c) for c in cpu], out
