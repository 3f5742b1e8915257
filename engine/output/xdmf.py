"""An XDMF index beside result.h5 so that ParaView (and VTK) open the particle frames as a
time series without copying any data: the XML only points into the HDF5 datasets."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import h5py
import numpy as np

# Per-point fields written as XDMF attributes, with their HDF5 number type.
_FIELDS = ("velocity", "pressure", "kind")


def _frame_keys(frames: h5py.Group) -> list[str]:
    # Frames are named 0, 1, 2...; sort numerically so that 10 follows 9.
    return sorted(frames.keys(), key=lambda k: int(k) if k.isdigit() else k)


def _number_type(dset: h5py.Dataset) -> tuple[str, int]:
    dt = dset.dtype
    if dt.kind == "f":
        return "Float", dt.itemsize
    if dt.kind == "u":
        return "UInt", dt.itemsize
    # XDMF calls a one-byte signed integer "Char"
    return ("Char", 1) if dt.itemsize == 1 else ("Int", dt.itemsize)


def _data_item(h5_name: str, path: str, dset: h5py.Dataset) -> str:
    ntype, prec = _number_type(dset)
    dims = " ".join(str(n) for n in dset.shape)
    return (
        f'<DataItem Dimensions="{dims}" NumberType="{ntype}" Precision="{prec}" '
        f'Format="HDF">{h5_name}:{path}</DataItem>'
    )


def _grid(h5_name: str, key: str, grp: h5py.Group, dim: int) -> str:
    pos = grp["position"]
    n = pos.shape[0]
    time = float(grp.attrs.get("time", float(key) if key.isdigit() else 0.0))
    # VTK's XDMF reader knows XY geometry, so 2-D frames need no z column written.
    geom_type = "XY" if dim == 2 else "XYZ"
    lines = [
        f'<Grid Name={quoteattr("frame_" + key)} GridType="Uniform">',
        f'<Time Value="{time!r}"/>',
        f'<Topology TopologyType="Polyvertex" NumberOfElements="{n}" NodesPerElement="1"/>',
        f'<Geometry GeometryType="{geom_type}">',
        _data_item(h5_name, pos.name, pos),
        "</Geometry>",
    ]
    for field in _FIELDS:
        if field not in grp:
            continue
        ds = grp[field]
        center_type = "Vector" if ds.ndim == 2 and ds.shape[1] > 1 else "Scalar"
        lines.append(f'<Attribute Name="{field}" AttributeType="{center_type}" Center="Node">')
        lines.append(_data_item(h5_name, ds.name, ds))
        lines.append("</Attribute>")
    lines.append("</Grid>")
    return "\n".join(lines)


def write_xdmf(h5_path: str | Path, xdmf_path: str | Path) -> Path:
    """Write an XDMF 3 file describing every `/frames/<k>` of `h5_path` as a temporal
    collection of Polyvertex grids. The HDF5 file is referenced by a path relative to the
    XDMF file, so the pair can be moved together."""
    h5_path = Path(h5_path)
    xdmf_path = Path(xdmf_path)
    h5_ref = os.path.relpath(h5_path.resolve(), xdmf_path.resolve().parent)
    with h5py.File(h5_path, "r") as f:
        dim = int(np.asarray(f.attrs.get("dimensions", 3)))
        frames = f.get("frames")
        grids = []
        if frames is not None:
            for key in _frame_keys(frames):
                grp = frames[key]
                if isinstance(grp, h5py.Group) and "position" in grp:
                    grids.append(_grid(h5_ref, key, grp, dim))
    body = "\n".join(grids)
    text = (
        '<?xml version="1.0" ?>\n'
        '<Xdmf Version="3.0" xmlns:xi="http://www.w3.org/2001/XInclude">\n'
        "<Domain>\n"
        '<Grid Name="frames" GridType="Collection" CollectionType="Temporal">\n'
        f"{body}\n"
        "</Grid>\n"
        "</Domain>\n"
        "</Xdmf>\n"
    )
    # Atomic: a reader never sees a half-written index.
    xdmf_path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=xdmf_path.parent, prefix=".xdmf-", suffix=".tmp")
    with os.fdopen(fd, "w", encoding="utf-8") as out:
        out.write(text)
    os.replace(tmp, xdmf_path)
    return xdmf_path
