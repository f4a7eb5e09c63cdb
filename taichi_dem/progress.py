"""Live progress of long phases: a tqdm bar on a terminal, plain lines in logs.

The protocol phases call a progress callable after every chunk of cycles:

    progress(phase, cycles, engine=e, targets={"criterion": 1e-4}, total=None,
             final=False, **values)

- `phase`: a label ("compaction", "confinement", "E2 (y-loading)" ...);
- `cycles`: cycles run in this phase so far;
- `values`: what the phase measures now (stress error, criterion, axial strain, q ...);
- `targets`: the value each of some `values` must reach to end the phase (a convergence
  criterion falls to its target; a strain rises to it);
- `total`: the phase's length in cycles when it is known (strain tests);
- `final=True`: the phase has ended (one last call with the last values);
- `engine`: the engine, for observers that look at the state (`recording.PhaseRecorder`);
  `Progress` ignores it.

`Progress` shows, per phase, the cycles per second, each target value against its target
and an estimated time left: from the cycles left when `total` is known, else from the
trend of the log-distance to the targets over the recent calls (convergence is roughly
exponential); "ETA ?" while the trend does not point to the targets. When the stream is
not a terminal (a log file, the study's `run.log`) it prints today's plain lines instead,
at most one every `interval` seconds:

    [confinement] cycle 7000 stress_error=0.852 criterion=0.447

`SampleProgress` follows a study's samples: done / running / left and the time left from
the wall times of the samples finished so far.
"""
import math
import sys
import time

__all__ = ["Progress", "SampleProgress", "eta_text"]

_clock = time.monotonic      # the progress clock (tests replace it)


def eta_text(seconds):
    """'ETA 1:05' style duration, 'ETA ?' when unknown."""
    if seconds is None or not math.isfinite(seconds) or seconds < 0:
        return "ETA ?"
    s = int(round(seconds))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"ETA {h}:{m:02d}:{s:02d}" if h else f"ETA {m}:{s:02d}"


def _is_terminal(stream):
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class _Phase:
    """What one phase has reported: start time, direction of each target, recent history."""

    def __init__(self, label, now):
        self.label, self.t0 = label, now
        self.direction = {}           # value name -> +1 (falls to target) / -1 (rises)
        self.history = []             # (time, cycles, log-distance to the targets)
        self.cycles = 0
        self.seen = None              # cycles of the last call

    def distance(self, values, targets):
        """Largest log-distance of a value from its target (0: all reached), or None."""
        worst = None
        for key, target in targets.items():
            v = values.get(key)
            if v is None or target is None or target <= 0 or not math.isfinite(v) or v <= 0:
                continue
            if key not in self.direction:
                self.direction[key] = 1 if v > target else -1
            d = max(0.0, self.direction[key] * math.log(v / target))
            worst = d if worst is None else max(worst, d)
        return worst

    def eta(self, now, cycles, total, distance):
        """Seconds left: from the cycle count (total known) or the distance's trend."""
        self.cycles = cycles
        if total:
            spent = now - self.t0
            return spent * (total - cycles) / cycles if cycles > 0 and spent > 0 else None
        if distance is None:
            return None
        self.history.append((now, cycles, distance))
        if distance == 0.0:
            return 0.0
        recent = [h for h in self.history if h[0] >= self.t0 + 0.5 * (now - self.t0)]
        if len(recent) < 3:
            return None
        t = [h[0] for h in recent]
        d = [h[2] for h in recent]
        tm, dm = sum(t) / len(t), sum(d) / len(d)
        var = sum((x - tm) ** 2 for x in t)
        if var <= 0:
            return None
        slope = sum((x - tm) * (y - dm) for x, y in zip(t, d)) / var
        return distance / -slope if slope < 0 else None


class Progress:
    """Progress of the protocol phases on `stream` (stderr): a bar on a terminal, else lines.

    enabled=False (`--quiet`) prints nothing; interval: seconds between plain lines;
    bar: None picks the bar when `stream` is a terminal, True / False force it.
    """

    def __init__(self, enabled=True, interval=2.0, stream=None, bar=None):
        self.enabled, self.interval = enabled, interval
        self.stream = sys.stderr if stream is None else stream
        self.bar = _is_terminal(self.stream) if bar is None else bool(bar)
        self._last = 0.0
        self._phase = None
        self._tqdm = None

    # -- the callback
    def __call__(self, phase, cycles, *, engine=None, targets=None, total=None, final=False,
                 **values):
        if not self.enabled:
            return
        now = _clock()
        if self._phase is None or self._phase.label != phase:
            self._close_bar()
            self._phase = _Phase(phase, now)
        repeat, self._phase.seen = cycles == self._phase.seen, cycles
        if self.bar:
            self._update_bar(now, cycles, targets or {}, total, final, values)
            return
        if (final and repeat) or now - self._last < self.interval:
            return              # a phase's closing call repeats its last line: not printed
        self._last = now
        text = " ".join(f"{k}={v:.3g}" for k, v in values.items())
        print(f"[{phase}] cycle {cycles} {text}", file=self.stream, flush=True)

    def close(self):
        """End the current bar (the run is over)."""
        self._close_bar()
        self._phase = None

    # -- terminal bar
    def _update_bar(self, now, cycles, targets, total, final, values):
        from tqdm import tqdm
        ph = self._phase
        eta = ph.eta(now, cycles, total, ph.distance(values, targets))
        if self._tqdm is None:
            if total:
                fmt = ("{desc}: {percentage:3.0f}%|{bar:16}| {n_fmt}/{total_fmt} cycles "
                       "[{elapsed}, {rate_fmt}]{postfix}")
            else:
                fmt = "{desc}: {n_fmt} cycles [{elapsed}, {rate_fmt}]{postfix}"
            self._tqdm = tqdm(total=total or None, desc=ph.label, unit="cycle", file=self.stream,
                              bar_format=fmt, mininterval=min(self.interval, 0.5), unit_scale=True,
                              dynamic_ncols=True, leave=True)
        parts = []
        for key, v in values.items():
            target = targets.get(key)
            parts.append(f"{key} {v:.3g}" + (f"/{target:.3g}" if target is not None else ""))
        parts.append("done" if final else eta_text(eta))
        self._tqdm.set_postfix_str(", ".join(parts), refresh=False)
        self._tqdm.update(max(0, cycles - self._tqdm.n))
        if final:
            self._close_bar()

    def _close_bar(self):
        if self._tqdm is not None:
            self._tqdm.refresh()
            self._tqdm.close()
            self._tqdm = None


class SampleProgress:
    """A study's samples: done / running / left, the time left from the finished samples.

    started(name) when a sample's process starts, finished(name, wall_s, ok) when it ends.
    On a terminal a tqdm bar over the samples; otherwise one line per finished sample.
    The time left: mean wall time of the samples finished in this call x the samples left
    (running ones count half) / the samples run at once.
    """

    def __init__(self, total, workers=1, stream=None, bar=None, enabled=True):
        self.total, self.workers, self.enabled = int(total), max(1, int(workers)), enabled
        self.stream = sys.stdout if stream is None else stream
        self.bar = _is_terminal(self.stream) if bar is None else bool(bar)
        self.done, self.failed, self.running, self.walls = 0, 0, set(), []
        self._tqdm = None
        if self.bar and self.enabled:
            from tqdm import tqdm
            self._tqdm = tqdm(total=self.total, desc="samples", unit="sample", file=self.stream,
                              bar_format="{desc}: {n_fmt}/{total_fmt} |{bar:16}| [{elapsed}]{postfix}",
                              dynamic_ncols=True)

    @property
    def left(self):
        return self.total - self.done - len(self.running)

    def eta(self):
        """Seconds left, or None before any sample has finished."""
        if not self.walls:
            return None
        mean = sum(self.walls) / len(self.walls)
        return mean * (self.left + 0.5 * len(self.running)) / self.workers

    def status(self):
        failed = f" ({self.failed} failed)" if self.failed else ""
        return (f"{self.done} done{failed}, {len(self.running)} running, {self.left} left, "
                f"{eta_text(self.eta())}")

    def started(self, name):
        self.running.add(name)
        if self._tqdm is not None:
            self._tqdm.set_postfix_str(self.status())

    def finished(self, name, wall_s, ok=True):
        self.running.discard(name)
        self.done += 1
        if ok:
            self.walls.append(float(wall_s))
        else:
            self.failed += 1
        if not self.enabled:
            return
        state = "done" if ok else "FAILED"
        if self._tqdm is not None:
            self._tqdm.set_postfix_str(self.status(), refresh=False)
            self._tqdm.update(1)
            self._tqdm.write(f"  {name}: {state} in {wall_s:.1f} s", file=self.stream)
        else:
            print(f"  [{self.done}/{self.total}] {name}: {state} in {wall_s:.1f} s; "
                  f"samples {self.status()}", file=self.stream, flush=True)

    def close(self):
        if self._tqdm is not None:
            self._tqdm.close()
            self._tqdm = None
