"""Offscreen visualization for the DEM: pictures, force chains, videos, plots, ParaView output.

Everything here takes plain NumPy arrays (no engine objects), so the engine, the
homogenization library and scripts can all call it.  Submodules:

- :mod:`viz.render`  -- PyVista offscreen snapshots of disks, ellipses, walls, force chains
- :mod:`viz.video`   -- :class:`VideoWriter`, streaming frames to MP4 or GIF
- :mod:`viz.vtkio`   -- ``.vtp`` particle / contact files and ``.pvd`` time series for ParaView
- :mod:`viz.plots`   -- matplotlib figures of the paper (rose, angle and branch-length
  histograms, stress-strain, porosity and moduli against ``a2``)

Importing :mod:`viz` is cheap: the heavy libraries (pyvista/vtk, matplotlib, imageio) are
imported only when a function that needs them is first used.  The offscreen environment
(``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow``, ``PYVISTA_OFF_SCREEN=true``) is set here
with ``os.environ.setdefault`` so callers need not; a value the caller set wins.
"""
from __future__ import annotations

import importlib
import os

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")

_EXPORTS = {
    # render
    "SnapshotRenderer": "render",
    "render_snapshot": "render",
    "render_frame": "render",
    "orientation_colors": "render",
    "scalar_colors": "render",
    # video
    "VideoWriter": "video",
    # ParaView
    "write_vtp_particles": "vtkio",
    "write_vtp_contacts": "vtkio",
    "PvdSeries": "vtkio",
    # plots
    "plot_rose": "plots",
    "plot_angle_histogram": "plots",
    "plot_branch_length": "plots",
    "plot_stress_strain": "plots",
    "plot_vs_a2": "plots",
    "plot_porosity_vs_a2": "plots",
    "plot_moduli_vs_a2": "plots",
    # helpers
    "atomic_path": "_atomic",
    "save_png": "_atomic",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        module = importlib.import_module(f".{_EXPORTS[name]}", __name__)
        value = getattr(module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'viz' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
