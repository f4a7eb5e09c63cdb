"""Checkpoints: the whole state of a run, written atomically every few minutes.

A checkpoint holds the engine state (`Engine.get_state`: bodies, walls, contact history,
servo state, clock), the assembly it was built from, the phase reached with its
progress (rows of a strain test so far, the cycle a phase started at), the random
generator state and the timings so far. `--resume` rebuilds the engine from it and
continues the phase; with one thread the result is bit-identical to an uninterrupted
run (with several threads the order of atomic force sums varies between runs).
"""
import json
import time
from pathlib import Path

import numpy as np

from .assembly import Assembly
from .outputs import write_npz

_ASSEMBLY = ("x", "angle", "mass", "inertia", "area", "disk_body", "disk_offset", "disk_radius")


class Checkpoint:
    """Checkpoints of one run in `path`, saved when `every_s` seconds have passed."""

    def __init__(self, path, every_s=180.0):
        self.path = Path(path)
        self.every_s = every_s
        self._last = time.monotonic()

    def due(self):
        return time.monotonic() - self._last >= self.every_s

    def save(self, phase, engine, meta, **arrays):
        """Write engine state, assembly, phase `meta` (JSON-able) and extra arrays."""
        a = engine.assembly
        data = {f"s_{k}": v for k, v in engine.get_state().items()}
        data.update({f"a_{k}": getattr(a, k) for k in _ASSEMBLY})
        if a.semi_axes is not None:
            data["a_semi_axes"] = a.semi_axes
        data.update({f"p_{k}": np.asarray(v) for k, v in arrays.items()})
        meta = dict(meta, phase=phase, saved_at=time.time())
        data["meta"] = np.array(json.dumps(meta))
        write_npz(self.path, **data)
        self._last = time.monotonic()

    def load(self):
        """The saved checkpoint as dict(meta, state, assembly, arrays), or None."""
        if not self.path.exists():
            return None
        with np.load(self.path, allow_pickle=False) as f:
            files = {k: f[k] for k in f.files}
        meta = json.loads(str(files.pop("meta")))
        pick = lambda prefix: {k[2:]: v for k, v in files.items() if k.startswith(prefix)}
        asm = pick("a_")
        assembly = Assembly(**{k: asm[k] for k in _ASSEMBLY}, semi_axes=asm.get("semi_axes"))
        return dict(meta=meta, state=pick("s_"), assembly=assembly, arrays=pick("p_"))

    def clear(self):
        if self.path.exists():
            self.path.unlink()
