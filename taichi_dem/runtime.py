"""Taichi runtime: one `ti.init` per (arch, precision, threads), chosen by the user.

Taichi holds one global runtime per process; re-initialising it frees every field,
so an `Engine` built before a change of precision or arch cannot be used after it.
"""
import os

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")

import taichi as ti  # noqa: E402

ARCHES = ("cpu", "cuda", "vulkan", "metal", "gpu")
PRECISIONS = ("float64", "float32")

_current = None


def real_type(precision):
    """Taichi float type for a precision name."""
    return ti.f64 if precision == "float64" else ti.f32


def init(arch="cpu", precision="float64", threads=None, debug=False):
    """Initialise Taichi for `arch` with default float `precision`; no-op if unchanged.

    threads: CPU worker threads (None: Taichi's default, all cores).
    """
    global _current
    if arch not in ARCHES:
        raise ValueError(f"arch={arch!r} is not one of {ARCHES}")
    if precision not in PRECISIONS:
        raise ValueError(f"precision={precision!r} is not one of {PRECISIONS}")
    if threads is not None and (int(threads) != threads or threads < 1):
        raise ValueError(f"threads={threads!r} must be a positive integer")
    key = (arch, precision, threads, debug)
    if key == _current:
        return
    kwargs = dict(arch=getattr(ti, arch), default_fp=real_type(precision),
                  default_ip=ti.i32, debug=debug, log_level=ti.WARN)
    if threads is not None:
        kwargs["cpu_max_num_threads"] = int(threads)
    ti.init(**kwargs)
    _current = key


def current():
    """(arch, precision, threads, debug) of the live runtime, or None."""
    return _current
