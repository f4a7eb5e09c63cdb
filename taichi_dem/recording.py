"""Videos of the run: frames of chosen phases rendered as the engine runs (scene `[video]`).

`PhaseRecorder` wraps the progress callable of `biaxial.run_biaxial` (see
`taichi_dem.progress` for the calls the phases make). For a phase named in
`video.phases` (compaction, confinement, e2, e1, full) it renders a frame at the first
call at or after each multiple of the interval (`video.every` cycles, or
`video.every_strain` of axial strain in the tests; default 1,000 cycles in the
preparation and 1/100 of each test), and one at the phase's last call, so the video ends
on the phase's final state. Each frame is streamed to `DIR/<phase>.mp4` (or `.gif`)
through `viz.VideoWriter` as it comes: no frame is kept. A frame: the grains coloured by
orientation (plain in the compaction, where they are still disks), force chains, the box,
the colour keys, and a panel with the phase's curve so far (stress error and criterion
against cycles in the preparation; q and volumetric strain against axial strain in the
tests) with a cursor at the frame. `video.paraview` also writes
`DIR/paraview/<phase>.pvd`, a time series of `.vtp` frames (grains, contacts).

What recording costs is measured: rendering frames per second against the engine's
cycles per second over the recorded phases (the one-time set-up, `setup_s`, apart), and
the slowdown of those phases ((engine + recording) / engine time, set-up included), written to `DIR/recording.json` and reported at the
end. A run without a video never builds a recorder: no rendering, no extra kernel launch.
"""
import math
import sys
import time
from pathlib import Path

import numpy as np

from . import biaxial, export, measure, protocol
from .scene import video_phases

__all__ = ["PhaseRecorder", "phase_key", "frame_due"]

_NAMES = {"compaction": "compaction", "confinement": "confinement", "e2": "E2 test",
          "e1": "E1 test", "full": "full test"}
PREPARATION_EVERY = 1000      # default cycles between frames in the preparation
TEST_FRAMES = 100             # default frames per test


def phase_key(label):
    """The `video.phases` name of a progress label ('E2 (y-loading)' -> 'e2'), or None."""
    key = label.split()[0].lower() if label else ""
    return key if key in _NAMES else None


def frame_due(value, next_due, step):
    """(due, next): a frame is due when `value` (cycles or strain) reached `next_due`;
    the next is the first multiple of `step` above `value`."""
    if value < next_due:
        return False, next_due
    return True, (math.floor(value / step) + 1) * step


class _Recording:
    """One phase's video (and ParaView series): its writer, layout, curve and costs."""

    def __init__(self, key, folder, video, renderer, layout, pvd):
        from viz.video import VideoWriter
        self.key, self.layout, self.renderer, self.pvd = key, layout, renderer, pvd
        self.path = folder / f"{key}.{video.format}"
        self.writer = VideoWriter(self.path, fps=video.fps)
        self.curve_x, self.series, self.targets = [], {}, {}
        self.next_due, self.last_frame = 0.0, None
        self.frames, self.record_s, self.t0, self.c0 = 0, 0.0, time.perf_counter(), None
        self.cycles, self.setup_s = 0, 0.0

    def close(self):
        self.writer.close()


class PhaseRecorder:
    """A progress callable that records videos of `scene.video.phases` into `folder`,
    then passes every call on to `progress`."""

    def __init__(self, progress, folder, scene):
        self.progress, self.scene, self.video = progress, scene, scene.video
        self.folder = Path(folder)
        self.phases = set(video_phases(scene.video.phases))
        self.current = None
        self.renderer = None
        self.static = None          # disk radii and grain of every disk (fixed in a phase)
        self.done = []              # finished recordings' reports
        self.stream = getattr(progress, "stream", sys.stderr)
        self.verbose = getattr(progress, "enabled", True)

    # -- the progress callback
    def __call__(self, phase, cycles, *, engine=None, final=False, **kw):
        self.progress(phase, cycles, engine=engine, final=final, **kw)
        key = phase_key(phase)
        if key not in self.phases or engine is None:
            return
        t0 = time.perf_counter()
        rec = self.current
        if rec is None or rec.key != key:
            self._finish()
            rec = self.current = self._open(key, engine, kw)
            rec.setup_s = time.perf_counter() - t0     # imports, offscreen context, encoder
            rec.t0 = t0
        if rec.c0 is None:
            rec.c0 = cycles
        values, targets = {k: v for k, v in kw.items() if k not in ("targets", "total")}, kw.get("targets") or {}
        test = key in ("e2", "e1", "full")
        self._add_point(rec, engine, cycles, values, targets, test)
        if test and self.video.every_strain > 0:
            due, rec.next_due = frame_due(values["axial_strain"], rec.next_due, self.video.every_strain)
        else:
            step = self.video.every or (max(1, (kw.get("total") or 0) // TEST_FRAMES) if test
                                        else PREPARATION_EVERY)
            due, rec.next_due = frame_due(cycles, rec.next_due, step)
        ends = final and not phase.endswith("(affine)")
        if due or (ends and rec.last_frame != cycles):
            self._frame(rec, engine, cycles, values, test)
        rec.cycles = cycles - rec.c0
        rec.record_s += time.perf_counter() - t0
        if ends:
            self._finish()

    # -- pieces
    def _open(self, key, engine, kw):
        from viz.compose import FrameLayout
        from viz.render import SnapshotRenderer
        w = int(self.video.width) // 32 * 32
        size = (w, w // 2)
        if self.renderer is None:
            self.renderer = SnapshotRenderer(size)
        test = key in ("e2", "e1", "full")
        strain = (kw.get("targets") or {}).get("axial_strain")
        oriented = key != "compaction" and (engine.clumped or engine.ellipses)
        layout = FrameLayout(size, panel="test" if test else "preparation", strain_max=strain,
                             orientation_key=oriented)
        pvd = None
        if self.video.paraview:
            from viz.vtkio import PvdSeries
            pvd = PvdSeries(self.folder / "paraview" / f"{key}.pvd")
        self.static = dict(disk_r=engine.radius.to_numpy().astype(float),
                           disk_body=measure.disk_bodies(engine), oriented=oriented)
        if engine.ellipses:
            self.static["semi_axes"] = engine.assembly.semi_axes.astype(float)
        return _Recording(key, self.folder, self.video, self.renderer, layout, pvd)

    def _add_point(self, rec, engine, cycles, values, targets, test):
        if test:
            rec.curve_x.append(values["axial_strain"])
            for k in ("q", "volumetric_strain"):
                rec.series.setdefault(k, []).append(values[k])
            return
        crit = "max speed" if self.scene.protocol.equilibrium == "speed" else "unbalanced force ratio"
        err = values.get("stress_error")
        if err is None:          # the affine pre-compaction reports the bulk stress
            err = protocol.stress_error(engine, self.scene.protocol.confinement)
        rec.curve_x.append(cycles)
        rec.series.setdefault("wall stress error", []).append(err)
        rec.series.setdefault(crit, []).append(values.get("criterion", np.nan))
        rec.targets = {"wall stress error": self.scene.protocol.stress_tolerance,
                       crit: targets.get("criterion", rec.targets.get(crit))}

    def _frame(self, rec, engine, cycles, values, test):
        x = engine.x.to_numpy().astype(float)
        angle = engine.angle.to_numpy().astype(float)
        box = measure.box(engine)
        xy = measure.disk_positions(engine)
        table = export.grain_contacts(engine)
        fn = table["fn"]
        st = self.static
        cell = dict(cell_tilt=measure.tilt(engine)) if engine.periodic else {}
        grains = biaxial.drawing(dict(st, x=x, angle=angle, disk_xy=xy, box=box, **cell))
        if not st["oriented"]:
            del grains["orientation"]
        chains = biaxial.force_chains(x, table)
        scene = dict(box=tuple(box), **grains, contacts=chains,
                     chain_width=0.2 * float(np.median(table["l"])) if len(fn) else None)
        img = rec.renderer.frame(**scene)
        if test:
            curve = dict(x=rec.curve_x, q=rec.series["q"], ev=rec.series["volumetric_strain"])
            cursor = values["axial_strain"]
            title = (f"{_NAMES[rec.key]}: axial strain {100 * cursor:.2f} %, "
                     f"q {1e-3 * values['q']:.1f} kPa, cycle {cycles}")
        else:
            curve = dict(x=rec.curve_x, series=rec.series, targets=rec.targets)
            cursor = cycles
            err = rec.series["wall stress error"][-1]
            title = f"{_NAMES[rec.key]}: cycle {cycles}, wall stress error {err:.3g}"
        fmax = float(fn.max()) if len(fn) else None
        rec.writer.append(rec.layout.compose(img, title=title, force_max=fmax, curve=curve,
                                             cursor=cursor))
        if rec.pvd is not None:
            self._paraview(rec, engine, xy, angle, chains["centre_a"], chains["centre_b"], fn, table)
        rec.frames += 1
        rec.last_frame = cycles

    def _paraview(self, rec, engine, xy, angle, ca, cb, fn, table):
        """ParaView files of a frame: the member disks, and the contacts as lines from
        centre ca to (the nearest image of) centre cb."""
        from viz.vtkio import write_vtp_contacts, write_vtp_particles
        folder = self.folder / "paraview" / rec.key
        t = engine.cycle * engine.dt
        grain = self.static["disk_body"]
        g = write_vtp_particles(folder / f"grains_{rec.frames:05d}.vtp", xy, self.static["disk_r"],
                                time=t, grain=grain, orientation=np.mod(angle[grain], np.pi))
        c = write_vtp_contacts(folder / f"contacts_{rec.frames:05d}.vtp", ca, cb, time=t, fn=fn,
                               ft=table["ft"])
        rec.pvd.append(t, g, part=0)
        rec.pvd.append(t, c, part=1)

    def _finish(self):
        rec, self.current = self.current, None
        if rec is None:
            return
        rec.close()
        wall = time.perf_counter() - rec.t0
        engine_s = max(wall - rec.record_s, 1e-9)
        per_frame = rec.record_s - rec.setup_s
        report = dict(phase=rec.key, file=rec.path.name, frames=rec.frames, cycles=rec.cycles,
                      engine_s=engine_s, record_s=rec.record_s, setup_s=rec.setup_s,
                      frames_per_s=rec.frames / per_frame if per_frame > 0 else None,
                      cycles_per_s=rec.cycles / engine_s,
                      slowdown=(engine_s + rec.record_s) / engine_s)
        self.done.append(report)
        if self.verbose:
            print(f"video: {rec.path} ({rec.frames} frames): {report['frames_per_s']:.2f} frames/s "
                  f"rendered against {report['cycles_per_s']:,.0f} cycles/s of the engine; "
                  f"the phase took {report['slowdown']:.2f}x its time without video",
                  file=self.stream, flush=True)

    def close(self):
        """Finish an open video, write `recording.json`; returns the phase reports."""
        self._finish()
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None
        if self.done:
            from .outputs import write_json
            write_json(self.folder / "recording.json", dict(phases=self.done))
        close = getattr(self.progress, "close", None)
        if close is not None:
            close()
        return self.done

    @property
    def enabled(self):
        return self.verbose
