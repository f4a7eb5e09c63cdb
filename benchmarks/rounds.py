"""Interleaved timing rounds: each round steps every engine in turn, so a shared machine's
drift hits them alike (the benchmarks that compare engines in one process use this)."""
import time


def interleaved_rounds(engines, rounds, steps, warm=0):
    """Seconds per cycle of each of `engines` (a sequence) in each of `rounds` rounds of
    `steps` cycles, each after `warm` untimed cycles: one list per engine, in order."""
    import taichi as ti
    times = [[] for _ in engines]
    for _ in range(rounds):
        for e, t in zip(engines, times):
            if warm:
                e.step(warm)
            ti.sync()
            t0 = time.perf_counter()
            e.step(steps)
            ti.sync()
            t.append((time.perf_counter() - t0) / steps)
    return times
