"""Taichi runtime: one `ti.init` per (arch, precision, threads), chosen by the user.

Taichi holds one global runtime per process; re-initialising it frees every field,
so an `Engine` built before a change of precision or arch cannot be used after it.

Arch: `cpu`; `cuda`, `vulkan`, `metal` (that device, else an `ArchError`: Taichi itself
would fall back to the CPU with a warning); `gpu`: the first of cuda, vulkan, metal this
machine has, else the CPU. `ran()` names the arch that actually runs ('cpu', 'cuda', ...),
which the engine's tuning and the run summary use.
"""
import functools
import os

os.environ.setdefault("TI_SKIP_VERSION_CHECK", "ON")
os.environ.setdefault("ENABLE_TAICHI_HEADER_PRINT", "0")

import taichi as ti  # noqa: E402

ARCHES = ("cpu", "cuda", "vulkan", "metal", "gpu")
GPU_ARCHES = ("cuda", "vulkan", "metal")
PRECISIONS = ("float64", "float32")
CACHE_SUFFIX = "_uncached_invariants"   # Taichi's offline cache directory + this (see init)

_current = None   # (arch that runs, precision, threads, debug)
_cache_dir = None  # the offline cache directory of every `init` in this process (see cache_dir)


class ArchError(ValueError):
    """The requested arch is not available on this machine."""


def real_type(precision):
    """Taichi float type for a precision name."""
    return ti.f64 if precision == "float64" else ti.f32


@functools.lru_cache(maxsize=None)
def _supported(name):
    try:
        return bool(ti.lang.misc.is_arch_supported(getattr(ti, name)))
    except Exception:   # a missing driver may raise instead of answering
        return False


def resolve(arch):
    """The arch that `arch` runs on here: 'cpu' or an available GPU arch.

    Raises ArchError for a named GPU arch this machine lacks."""
    if arch not in ARCHES:
        raise ValueError(f"arch={arch!r} is not one of {ARCHES}")
    if arch == "cpu":
        return "cpu"
    if arch == "gpu":
        return next((a for a in GPU_ARCHES if _supported(a)), "cpu")
    if not _supported(arch):
        raise ArchError(f"numerics.arch={arch!r}: no {arch} device or driver on this machine; "
                        f"use --arch gpu (any GPU, else the CPU) or --arch cpu")
    return arch


def _name(arch):
    """'cpu' for Taichi's CPU archs (x64, arm64), else Taichi's name."""
    name = getattr(arch, "name", str(arch)).split(".")[-1]
    return "cpu" if name in ("x64", "arm64") else name


def init(arch="cpu", precision="float64", threads=None, debug=False):
    """Initialise Taichi for `arch` with default float `precision`; no-op if unchanged.

    threads: CPU worker threads (None: Taichi's default, all cores). Returns the arch
    that runs (see `ran`).
    """
    global _current
    if precision not in PRECISIONS:
        raise ValueError(f"precision={precision!r} is not one of {PRECISIONS}")
    if threads is not None and (int(threads) != threads or threads < 1):
        raise ValueError(f"threads={threads!r} must be a positive integer")
    if _current is not None and arch == _current[0] or arch == "cpu":
        target = arch
    else:
        target = resolve(arch)
    key = (target, precision, threads, debug)
    if key == _current:
        return target
    # cache_loop_invariant_global_vars: Taichi 1.7's pass keeps a field element read at a
    # fixed index in a register across an inner loop that writes the same field at a
    # run-time index, in a serial loop (taichi-dev/taichi#8578): the walls' servo read
    # stale wall positions in `schedule.serial_cycles`. The offline cache's key omits
    # that option, so these kernels get a cache directory of their own.
    kwargs = dict(arch=getattr(ti, target), default_fp=real_type(precision),
                  default_ip=ti.i32, debug=debug, log_level=ti.WARN,
                  cache_loop_invariant_global_vars=False)
    if not os.environ.get("TI_OFFLINE_CACHE_FILE_PATH"):
        kwargs["offline_cache_file_path"] = cache_dir()
    if threads is not None:
        kwargs["cpu_max_num_threads"] = int(threads)
    ti.init(**kwargs)
    from taichi.lang import impl
    actual = _name(impl.current_cfg().arch)
    if actual != target:    # Taichi fell back on its own
        _current = None
        raise ArchError(f"numerics.arch={arch!r}: Taichi could not start {target} and fell "
                        f"back to {actual}; use --arch gpu (any GPU, else the CPU) or --arch cpu")
    _current = key
    return target


def reset():
    """Free every field and kernel (`ti.reset`); the next `init` starts a fresh runtime.

    Taichi's offline cache keys a kernel by the ids of the fields it reads, which count
    every field allocated since the runtime started: after a reset the same scene gets
    the same ids as in a fresh process, so its kernels load from the cache instead of
    compiling again. The reset also writes the kernels compiled so far to the cache.
    """
    global _current
    if _current is not None:
        ti.reset()
        _current = None


def cache_dir():
    """Taichi's offline cache directory for this package's kernels, the same on every `init`.

    Taichi's default directory (`~/.cache/taichi/ticache`) plus CACHE_SUFFIX, read once:
    `ti.init` writes the path it was given into Taichi's default config, so reading the
    default again after an `init` would append the suffix once more. The user's
    `TI_OFFLINE_CACHE_FILE_PATH`, when set, is used as it is.
    """
    global _cache_dir
    user = os.environ.get("TI_OFFLINE_CACHE_FILE_PATH")
    if user:
        return user
    if _cache_dir is None:
        default = ti.lang.impl.default_cfg().offline_cache_file_path
        _cache_dir = default if default.endswith(CACHE_SUFFIX) else default + CACHE_SUFFIX
    return _cache_dir


def current():
    """(arch that runs, precision, threads, debug) of the live runtime, or None."""
    return _current


def ran():
    """The arch the live runtime runs on ('cpu', 'cuda', 'vulkan', 'metal'), or None."""
    return _current[0] if _current else None
