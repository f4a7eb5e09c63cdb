"""ParaView output: ``.vtp`` particle and contact files and a ``.pvd`` time series.

Written directly as VTK XML PolyData (``format="binary"``: base64 of raw little-endian
arrays, each preceded by its byte count as UInt64), with no dependency on VTK, so the engine
can write them off the hot path cheaply.  Every file is written atomically.

- particles: one point per disk (z = 0) with a vertex cell each, point data ``radius``
  plus any arrays given (per-disk scalars, or (N, 2)/(N, 3) vectors; 2D vectors get z = 0).
  In ParaView: *Point Gaussian* (scale by ``radius``, *Scale Factor* 1) or *Glyph* (sphere,
  scale by ``radius``, factor 2) shows the disks.
- contacts: one line cell from ``centre_a`` to ``centre_b`` per contact, cell data as given
  (``fn``...).  *Tube* with *Vary Radius by Scalar* draws force chains.
- :class:`PvdSeries`: a collection of ``(time, file)`` entries, rewritten atomically after
  each :meth:`PvdSeries.append`, so ParaView can open the series while the run goes on.
"""
from __future__ import annotations

import base64
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ._atomic import write_text_atomic

__all__ = ["write_vtp_particles", "write_vtp_contacts", "PvdSeries"]

_VTK_TYPES = {
    np.dtype("float64"): "Float64",
    np.dtype("float32"): "Float32",
    np.dtype("int64"): "Int64",
    np.dtype("int32"): "Int32",
    np.dtype("int16"): "Int16",
    np.dtype("int8"): "Int8",
    np.dtype("uint64"): "UInt64",
    np.dtype("uint32"): "UInt32",
    np.dtype("uint16"): "UInt16",
    np.dtype("uint8"): "UInt8",
}


def _as_vtk_array(values, n, name):
    """-> contiguous little-endian array (n,) or (n, c), with 2-vectors padded to 3."""
    a = np.asarray(values)
    if a.dtype == bool:
        a = a.astype(np.uint8)
    elif a.dtype.kind == "f" and a.dtype.newbyteorder("=") not in _VTK_TYPES:
        a = a.astype(np.float64)  # float16, longdouble
    elif a.dtype.kind not in "fiu":
        raise TypeError(f"array {name!r}: dtype {a.dtype} cannot go to VTK")
    if a.ndim == 0:
        a = np.full(n, a)
    if a.shape[0] != n:
        raise ValueError(f"array {name!r} has {a.shape[0]} rows, expected {n}")
    if a.ndim > 2:
        a = a.reshape(n, -1)
    if a.ndim == 2 and a.shape[1] == 2:  # 2D vectors -> 3D so ParaView treats them as vectors
        a = np.column_stack([a, np.zeros(n, dtype=a.dtype)])
    return np.ascontiguousarray(a.astype(a.dtype.newbyteorder("<"), copy=False))


def _data_array(name, a):
    a = np.asarray(a)
    comps = 1 if a.ndim == 1 else a.shape[1]
    raw = a.tobytes()
    payload = base64.b64encode(np.uint64(len(raw)).astype("<u8").tobytes() + raw).decode("ascii")
    vtype = _VTK_TYPES[a.dtype.newbyteorder("=")]
    attrs = f'type="{vtype}" Name="{name}" NumberOfComponents="{comps}" format="binary"'
    return f"        <DataArray {attrs}>\n          {payload}\n        </DataArray>\n"


def _points3(xy, name):
    xy = np.asarray(xy, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] not in (2, 3):
        raise ValueError(f"{name} must be (n, 2) or (n, 3), got shape {xy.shape}")
    if xy.shape[1] == 2:
        xy = np.column_stack([xy, np.zeros(len(xy))])
    return np.ascontiguousarray(xy)


def _polydata_xml(points, *, verts=None, lines=None, point_data=None, cell_data=None,
                  field_data=None):
    n_pts = len(points)
    n_verts = 0 if verts is None else len(verts[1])
    n_lines = 0 if lines is None else len(lines[1])
    out = ['<?xml version="1.0"?>\n',
           '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">\n',
           "  <PolyData>\n"]
    if field_data:
        out.append("    <FieldData>\n")
        for k, v in field_data.items():
            v = np.atleast_1d(np.asarray(v, dtype=np.float64))
            out.append(_data_array(k, v).replace('format="binary"',
                                                 f'NumberOfTuples="{len(v)}" format="binary"'))
        out.append("    </FieldData>\n")
    out.append(f'    <Piece NumberOfPoints="{n_pts}" NumberOfVerts="{n_verts}" '
               f'NumberOfLines="{n_lines}" NumberOfStrips="0" NumberOfPolys="0">\n')
    for tag, data in (("PointData", point_data), ("CellData", cell_data)):
        out.append(f"      <{tag}>\n")
        for k, v in (data or {}).items():
            out.append(_data_array(k, v))
        out.append(f"      </{tag}>\n")
    out.append("      <Points>\n" + _data_array("Points", points) + "      </Points>\n")
    for tag, cells in (("Verts", verts), ("Lines", lines)):
        if cells is not None:
            conn, offs = cells
            out.append(f"      <{tag}>\n" + _data_array("connectivity", conn)
                       + _data_array("offsets", offs) + f"      </{tag}>\n")
    out.append("    </Piece>\n  </PolyData>\n</VTKFile>\n")
    return "".join(out)


def write_vtp_particles(path, disk_xy, disk_r, *, time=None, **point_data) -> Path:
    """Write disks as points with a ``radius`` array (and ``point_data``) to ``path`` (.vtp).

    ``point_data``: name -> per-disk array, (N,) scalars or (N, 2|3) vectors, e.g.
    ``grain=disk_grain, velocity=v, angle=theta``.  ``time`` is stored as field data
    ``TimeValue`` (ParaView reads it).  Returns ``path``.
    """
    pts = _points3(disk_xy, "disk_xy")
    n = len(pts)
    pd = {"radius": _as_vtk_array(np.broadcast_to(np.asarray(disk_r, dtype=np.float64), (n,)), n, "radius")}
    for k, v in point_data.items():
        pd[k] = _as_vtk_array(v, n, k)
    ids = np.arange(n, dtype=np.int64)
    fd = None if time is None else {"TimeValue": [float(time)]}
    text = _polydata_xml(pts, verts=(ids, ids + 1), point_data=pd, field_data=fd)
    return write_text_atomic(path, text)


def write_vtp_contacts(path, centre_a, centre_b, *, time=None, **cell_data) -> Path:
    """Write contacts as line cells from ``centre_a`` to ``centre_b`` to ``path`` (.vtp).

    ``cell_data``: name -> per-contact array, e.g. ``fn=fn, ft=ft, n_sub=n_sub``.
    Points ``2i`` and ``2i+1`` are the ends of contact ``i``.  Returns ``path``.
    """
    a = _points3(centre_a, "centre_a")
    b = _points3(centre_b, "centre_b")
    if len(a) != len(b):
        raise ValueError(f"centre_a has {len(a)} rows, centre_b {len(b)}")
    m = len(a)
    pts = np.empty((2 * m, 3))
    pts[0::2], pts[1::2] = a, b
    cd = {k: _as_vtk_array(v, m, k) for k, v in cell_data.items()}
    fd = None if time is None else {"TimeValue": [float(time)]}
    conn = np.arange(2 * m, dtype=np.int64)
    offs = 2 * np.arange(1, m + 1, dtype=np.int64)
    text = _polydata_xml(pts, lines=(conn, offs), cell_data=cd, field_data=fd)
    return write_text_atomic(path, text)


class PvdSeries:
    """A ParaView ``.pvd`` collection, rewritten atomically after each :meth:`append`.

    >>> series = PvdSeries("out/particles.pvd")             # doctest: +SKIP
    >>> path = write_vtp_particles("out/particles_0001.vtp", xy, r)
    >>> series.append(t, path)

    File names are stored relative to the ``.pvd``'s folder (so the output folder can be
    moved).  ``resume=True`` keeps the entries of an existing file (a restarted run);
    otherwise an existing file is replaced at the first append.  ``part`` tells apart
    several datasets at one time (e.g. particles 0, contacts 1).
    """

    def __init__(self, path, *, resume=False):
        self.path = Path(path)
        self.entries: list[tuple[float, int, str]] = []
        if resume and self.path.exists():
            root = ET.parse(self.path).getroot()
            for ds in root.iter("DataSet"):
                self.entries.append((float(ds.get("timestep", 0.0)), int(ds.get("part", 0)),
                                     ds.get("file")))

    def __len__(self):
        return len(self.entries)

    def append(self, time, file, *, part=0) -> Path:
        """Add ``(time, file)`` and rewrite the ``.pvd``; return its path."""
        file = Path(file)
        folder = self.path.parent.resolve()
        try:
            rel = os.path.relpath(file.resolve(), folder)
        except ValueError:  # another drive on Windows
            rel = str(file.resolve())
        self.entries.append((float(time), int(part), Path(rel).as_posix()))
        return self.write()

    def write(self) -> Path:
        lines = ['<?xml version="1.0"?>\n',
                 '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n',
                 "  <Collection>\n"]
        for t, part, f in self.entries:
            fq = f.replace("&", "&amp;").replace('"', "&quot;").replace("<", "&lt;")
            lines.append(f'    <DataSet timestep="{t!r}" group="" part="{part}" file="{fq}"/>\n')
        lines.append("  </Collection>\n</VTKFile>\n")
        return write_text_atomic(self.path, "".join(lines))

