"""Inundation products on a regular x-y grid, accumulated during the run.

Saved frames are too sparse in time to catch the peak depth or the first arrival, so the time
loop calls `InundationGrid.update` every step (or every few steps): it is a handful of
vectorised numpy passes over the fluid particles, about a millisecond for 1e5 particles.

Per cell and over the whole run:
- max_depth: water surface minus terrain, the surface being the highest fluid particle in the
  cell plus dx/2 (the particle's own half-spacing);
- max_speed: the largest depth-averaged horizontal speed, i.e. |mean (u, v)| of the particles in
  the cell (single SPH particles splash; the column mean is what maps of speed mean);
- arrival_time[j]: the first time the depth exceeded thresholds[j] (NaN: never);
- max_momentum_flux: the largest h * u^2 with the same depth-averaged speed (load on buildings).

Rows are y (south to north), columns x, as in the HDF5 `/inundation/` group; GeoTIFF export
flips rows because rasters run north to south.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import h5py
import numpy as np

TerrainHeight = Callable[[np.ndarray, np.ndarray], np.ndarray]

GROUP = "inundation"


def _evaluate_terrain(
    terrain: TerrainHeight | np.ndarray | float, xx: np.ndarray, yy: np.ndarray
) -> np.ndarray:
    if callable(terrain):
        try:
            z = np.asarray(terrain(xx, yy), dtype=float)
        except (TypeError, ValueError):
            # A scalar-only function: evaluate point by point (once, at construction).
            z = np.vectorize(lambda a, b: float(terrain(a, b)))(xx, yy)
        return np.broadcast_to(z, xx.shape).astype(float, copy=True)
    z = np.asarray(terrain, dtype=float)
    if z.ndim == 0:
        return np.full(xx.shape, float(z))
    if z.shape != xx.shape:
        raise ValueError(f"terrain grid has shape {z.shape}, the inundation grid {xx.shape}")
    return z.copy()


class InundationGrid:
    """Running maxima and arrival times on cells of size `spacing` covering
    [xmin, xmax] x [ymin, ymax]. `terrain_height` is a function z(x, y) taking numpy arrays of
    cell-centre coordinates, or a (ny, nx) array of heights at the cell centres, or a constant.
    """

    def __init__(
        self,
        xmin: float,
        xmax: float,
        ymin: float,
        ymax: float,
        spacing: float,
        terrain_height: TerrainHeight | np.ndarray | float,
        thresholds: Sequence[float] = (0.01, 0.1, 0.5),
        crs: Any = None,
    ) -> None:
        if not spacing > 0:
            raise ValueError("spacing must be positive")
        if not (xmax > xmin and ymax > ymin):
            raise ValueError("the grid needs xmax > xmin and ymax > ymin")
        self.spacing = float(spacing)
        self.xmin, self.ymin = float(xmin), float(ymin)
        # Round up so the grid covers the whole box; the 1e-9 avoids a sliver cell from
        # floating-point noise when the box is an exact multiple of the spacing.
        self.nx = max(1, math.ceil((xmax - xmin) / spacing - 1e-9))
        self.ny = max(1, math.ceil((ymax - ymin) / spacing - 1e-9))
        self.x = self.xmin + (np.arange(self.nx) + 0.5) * self.spacing
        self.y = self.ymin + (np.arange(self.ny) + 0.5) * self.spacing
        xx, yy = np.meshgrid(self.x, self.y)
        self.terrain = _evaluate_terrain(terrain_height, xx, yy)
        self.thresholds = np.asarray(sorted(float(t) for t in thresholds), dtype=float)
        self.crs = crs
        shape = (self.ny, self.nx)
        self.max_depth = np.zeros(shape)
        self.max_speed = np.zeros(shape)
        self.max_momentum_flux = np.zeros(shape)
        self.arrival_time = np.full((len(self.thresholds), *shape), np.nan)
        self.updates = 0
        self.last_time: float | None = None

    # -- construction from a scene -------------------------------------------------------
    @classmethod
    def from_scene(
        cls,
        scene: Any,
        terrain_height: TerrainHeight | np.ndarray | float | None = None,
        *,
        spacing: float | None = None,
        thresholds: Sequence[float] | None = None,
        crs: Any = None,
    ) -> InundationGrid:
        """A grid over the scene's domain in plan view. Spacing: `spacing`, else the scene's
        `outputs.inundation_spacing` if it has one, else 2 dx. Without a terrain, the ground is
        the domain floor raised by the tops of the obstacle boxes. A 2-D scene (x, z) gets a
        single row of cells; pass its positions as (N, 2) to `update`."""
        outputs = getattr(scene, "outputs", None)
        if spacing is None:
            spacing = getattr(outputs, "inundation_spacing", None) or 2.0 * scene.dx
        if thresholds is None:
            thresholds = getattr(outputs, "inundation_thresholds", None) or (0.01, 0.1, 0.5)
        lo, hi = scene.domain.min, scene.domain.max
        if scene.dimensions == 2:
            xmin, xmax, ymin, ymax = lo[0], hi[0], -0.5 * spacing, 0.5 * spacing
        else:
            xmin, xmax, ymin, ymax = lo[0], hi[0], lo[1], hi[1]
        if terrain_height is None:
            terrain_height = _box_ground(scene)
        return cls(xmin, xmax, ymin, ymax, spacing, terrain_height, thresholds, crs)

    # -- accumulation --------------------------------------------------------------------
    def update(
        self, t: float, fluid_positions: np.ndarray, fluid_velocities: np.ndarray, dx: float
    ) -> None:
        """Fold in the fluid state at time t. Positions/velocities are (N, 3) (x, y, z) or, for
        2-D scenes, (N, 2) (x, z). Particles outside the grid are ignored."""
        pos = np.asarray(fluid_positions, dtype=float)
        vel = np.asarray(fluid_velocities, dtype=float)
        if pos.ndim != 2 or pos.shape[0] == 0:
            self._tick(t)
            return
        if pos.shape[1] == 2:
            x, y, z = pos[:, 0], np.full(len(pos), self.y[0]), pos[:, 1]
            u, v = vel[:, 0], np.zeros(len(vel))
        else:
            x, y, z = pos[:, 0], pos[:, 1], pos[:, 2]
            u, v = vel[:, 0], vel[:, 1]
        ix = np.floor((x - self.xmin) / self.spacing).astype(np.int64)
        iy = np.floor((y - self.ymin) / self.spacing).astype(np.int64)
        inside = (ix >= 0) & (ix < self.nx) & (iy >= 0) & (iy < self.ny)
        if not inside.all():
            ix, iy, z, u, v = ix[inside], iy[inside], z[inside], u[inside], v[inside]
        cell = iy * self.nx + ix
        ncell = self.nx * self.ny

        top = np.full(ncell, -np.inf)
        np.maximum.at(top, cell, z)
        count = np.bincount(cell, minlength=ncell)
        wet = count > 0
        surface = top[wet] + 0.5 * dx
        terrain = self.terrain.ravel()[wet]
        depth = np.clip(surface - terrain, 0.0, None)
        depth = np.where(np.isnan(depth), 0.0, depth)  # no terrain data there: no depth
        n = count[wet]
        um = np.bincount(cell, weights=u, minlength=ncell)[wet] / n
        vm = np.bincount(cell, weights=v, minlength=ncell)[wet] / n
        speed2 = um * um + vm * vm
        flux = depth * speed2

        idx = np.flatnonzero(wet)
        md = self.max_depth.reshape(-1)  # views: updates land in the 2-D arrays
        ms = self.max_speed.reshape(-1)
        mf = self.max_momentum_flux.reshape(-1)
        md[idx] = np.maximum(md[idx], depth)
        ms[idx] = np.maximum(ms[idx], np.sqrt(speed2))
        mf[idx] = np.maximum(mf[idx], flux)
        arr = self.arrival_time.reshape(len(self.thresholds), -1)
        for j, thr in enumerate(self.thresholds):
            first = np.isnan(arr[j, idx]) & (depth > thr)
            arr[j, idx[first]] = t
        self._tick(t)

    def _tick(self, t: float) -> None:
        self.updates += 1
        self.last_time = float(t)

    # -- products ------------------------------------------------------------------------
    def wet_mask(self, threshold: float | None = None) -> np.ndarray:
        """Cells whose maximum depth exceeded `threshold` (default: the smallest threshold)."""
        thr = float(self.thresholds[0] if threshold is None else threshold)
        return self.max_depth > thr

    @property
    def transform(self):  # noqa: ANN201 - rasterio.Affine, imported lazily
        """Affine transform of the north-up raster (row 0 = northernmost row)."""
        from affine import Affine

        top = self.ymin + self.ny * self.spacing
        return Affine(self.spacing, 0.0, self.xmin, 0.0, -self.spacing, top)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the cell edges, for plotting."""
        return (
            self.xmin,
            self.xmin + self.nx * self.spacing,
            self.ymin,
            self.ymin + self.ny * self.spacing,
        )

    def write(self, h5file: h5py.File | h5py.Group | str | Path) -> None:
        """Store the grids in `/inundation/` (replacing an existing group). Also the way to
        checkpoint the accumulator: `InundationGrid.read` of the same group resumes it."""
        if isinstance(h5file, str | Path):
            with h5py.File(h5file, "a") as f:
                self.write(f)
            return
        if GROUP in h5file:
            del h5file[GROUP]
        g = h5file.create_group(GROUP)
        g["x"] = self.x
        g["y"] = self.y
        g["terrain"] = self.terrain
        g["max_depth"] = self.max_depth
        g["max_speed"] = self.max_speed
        g["arrival_time"] = self.arrival_time
        g["max_momentum_flux"] = self.max_momentum_flux
        g["thresholds"] = self.thresholds
        g.attrs["thresholds"] = self.thresholds
        g.attrs["spacing"] = self.spacing
        g.attrs["origin"] = np.array([self.xmin, self.ymin])
        g.attrs["updates"] = self.updates
        if self.last_time is not None:
            g.attrs["last_time"] = self.last_time
        g["x"].attrs["units"] = g["y"].attrs["units"] = "m"
        g["max_depth"].attrs["units"] = "m"
        g["max_speed"].attrs["units"] = "m/s"
        g["arrival_time"].attrs["units"] = "s"
        g["max_momentum_flux"].attrs["units"] = "m3/s2"
        if self.crs is not None:
            g.attrs["crs"] = _crs_text(self.crs)

    @classmethod
    def read(cls, h5file: h5py.File | h5py.Group | str | Path) -> InundationGrid:
        """Load a grid written by `write` (for post-processing: maps, scores, exports)."""
        if isinstance(h5file, str | Path):
            with h5py.File(h5file, "r") as f:
                return cls.read(f)
        g = h5file[GROUP]
        x, y = g["x"][()], g["y"][()]
        spacing = float(g.attrs.get("spacing", x[1] - x[0] if len(x) > 1 else y[1] - y[0]))
        xmin, ymin = x[0] - spacing / 2, y[0] - spacing / 2
        terrain = g["terrain"][()] if "terrain" in g else 0.0
        thresholds = g["thresholds"][()] if "thresholds" in g else g.attrs["thresholds"]
        crs = g.attrs.get("crs")
        grid = cls(
            xmin,
            xmin + len(x) * spacing,
            ymin,
            ymin + len(y) * spacing,
            spacing,
            terrain,
            [float(t) for t in np.atleast_1d(thresholds)],
            crs if crs else None,
        )
        grid.max_depth = g["max_depth"][()]
        grid.max_speed = g["max_speed"][()]
        grid.arrival_time = g["arrival_time"][()]
        grid.max_momentum_flux = g["max_momentum_flux"][()]
        grid.updates = int(g.attrs.get("updates", 0))
        if "last_time" in g.attrs:
            grid.last_time = float(g.attrs["last_time"])
        return grid

    def export_geotiff(self, path: str | Path, crs: Any = None) -> Path:
        """A float32 GeoTIFF with one band per product (max_depth, max_speed,
        max_momentum_flux, arrival_time_<threshold>...), band descriptions naming them, NaN as
        nodata for arrival. `crs`: anything rasterio accepts (EPSG code, WKT, CRS)."""
        import rasterio

        crs = crs if crs is not None else self.crs
        if crs is None:
            raise ValueError("export_geotiff needs a CRS (the terrain has none)")
        bands = [
            ("max_depth", self.max_depth),
            ("max_speed", self.max_speed),
            ("max_momentum_flux", self.max_momentum_flux),
        ]
        bands += [
            (f"arrival_time_{thr:g}m", self.arrival_time[j])
            for j, thr in enumerate(self.thresholds)
        ]
        path = Path(path)
        tmp = path.with_name(f".{path.name}.tmp")
        with rasterio.open(
            tmp,
            "w",
            driver="GTiff",
            height=self.ny,
            width=self.nx,
            count=len(bands),
            dtype="float32",
            crs=crs,
            transform=self.transform,
            nodata=np.nan,
        ) as dst:
            for k, (name, data) in enumerate(bands, start=1):
                dst.write(np.flipud(data).astype(np.float32), k)  # rasters run north to south
                dst.set_band_description(k, name)
        tmp.replace(path)
        return path

    def inundated_geojson(self, threshold: float | None = None) -> dict:
        """The area whose maximum depth exceeded `threshold` as a GeoJSON FeatureCollection of
        polygons (unions of wet cells) in the grid's coordinates."""
        from rasterio.features import shapes

        thr = float(self.thresholds[0] if threshold is None else threshold)
        mask = np.flipud(self.wet_mask(thr)).astype(np.uint8)
        features = [
            {"type": "Feature", "geometry": geom, "properties": {"threshold_m": thr}}
            for geom, value in shapes(mask, mask=mask.astype(bool), transform=self.transform)
            if value == 1
        ]
        fc: dict = {"type": "FeatureCollection", "features": features}
        if self.crs is not None:
            fc["crs"] = {"type": "name", "properties": {"name": _crs_text(self.crs)}}
        return fc

    def write_geojson(self, path: str | Path, threshold: float | None = None) -> Path:
        path = Path(path)
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text(json.dumps(self.inundated_geojson(threshold)))
        tmp.replace(path)
        return path


def crs_from_sidecar(stl_path: str | Path | None) -> str | None:
    """The CRS recorded beside a terrain STL (`<stem>.meta.json`, written by the terrain
    tools, key "crs"), or None: an STL alone carries no CRS, and then no GeoTIFF is made."""
    if not stl_path:
        return None
    p = Path(stl_path)
    meta = p.with_name(p.stem + ".meta.json")
    try:
        crs = json.loads(meta.read_text()).get("crs")
    except (OSError, ValueError, AttributeError):
        return None
    return str(crs) if crs else None


def _crs_text(crs: Any) -> str:
    if isinstance(crs, str):
        return crs
    if isinstance(crs, int):
        return f"EPSG:{crs}"
    to_string = getattr(crs, "to_string", None)
    return to_string() if callable(to_string) else str(crs)


def _box_ground(scene: Any) -> TerrainHeight:
    """Ground height of a box scene: the domain floor, raised where an obstacle box stands."""
    floor = float(scene.domain.min[-1])
    boxes = [b for b in getattr(scene.obstacles, "boxes", [])]
    two_d = scene.dimensions == 2

    def height(xx: np.ndarray, yy: np.ndarray) -> np.ndarray:
        z = np.full(np.shape(xx), floor)
        for b in boxes:
            if two_d:
                inside = (xx >= b.min[0]) & (xx <= b.max[0])
            else:
                inside = (xx >= b.min[0]) & (xx <= b.max[0]) & (yy >= b.min[1]) & (yy <= b.max[1])
            z = np.where(inside, np.maximum(z, b.max[-1]), z)
        return z

    return height
