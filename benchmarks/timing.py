"""Shared by the benchmarks: best-of-N wall time of a call."""
import time


def best(fn, repeat):
    """(shortest wall time [s] of `repeat` calls of fn, result of the last call)."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out
