"""PNG images of a run, rendered without a display.

- `frame_<k>.png` per saved frame: pyvista, water particles coloured by speed (one colour
  scale for all frames, so frames compare) over the grey, shaded wall/terrain particles; a 3-D
  view for 3-D scenes, a side view (x right, z up) for 2-D scenes.
- plan-view maps of `/inundation/` (max_depth, max_speed, max_momentum_flux,
  arrival_time_<threshold>) with matplotlib: colour legend, scale bar, axes in metres, drawn
  over a hillshade of the terrain; a 2-D scene's single row of cells becomes a profile plot.
- optionally `frames.gif`, the frame images as an animation (imageio).

Every file is written under a temporary name and renamed into place, so a page polling the
directory never serves half an image.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

# Slow water deep blue, fast water light cyan ("foam"): reads as water and stays visible on
# the pale background; walls are grey so that only water carries colour.
WATER_COLORS = ["#08306b", "#08519c", "#2171b5", "#00a6d6", "#5fd3ef", "#bff3ff"]
WALL_COLOR = "#9a9a9a"
TERRAIN_COLOR = "#b9b4a8"  # the ground surface, when result.h5 has the terrain grid
STRUCTURE_COLOR = "#b5651d"  # structures (kind 2) stand out from the terrain
BACKGROUND = ("#ffffff", "#dbe4ee")  # bottom, top of the gradient


def water_cmap():  # noqa: ANN201 - matplotlib Colormap
    from matplotlib.colors import LinearSegmentedColormap

    return LinearSegmentedColormap.from_list("runup_water", WATER_COLORS)


# -- file helpers -----------------------------------------------------------------------------
def _atomic(path: Path, write: Callable[[Path], None]) -> Path:
    """Call write(tmp) then rename tmp to path (same directory, so the rename is atomic)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}-", suffix=path.suffix)
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _save_png(img: np.ndarray, path: Path) -> Path:
    import imageio.v3 as iio

    return _atomic(path, lambda tmp: iio.imwrite(tmp, img, extension=".png"))


def _frame_keys(frames: h5py.Group) -> list[str]:
    return sorted(frames.keys(), key=lambda k: int(k) if k.isdigit() else k)


def _scene(f: h5py.File) -> dict[str, Any]:
    try:
        return json.loads(f.attrs["scene"])
    except (KeyError, TypeError, ValueError):
        return {}


def _camera_settings(scene: dict[str, Any]) -> dict[str, Any]:
    """Optional view settings from the scene (outputs.camera / outputs.image_size), so the
    scene can set them once the schema grows those fields; defaults otherwise."""
    outputs = scene.get("outputs") or {}
    cam = outputs.get("camera") or {}
    return cam if isinstance(cam, dict) else {}


# -- 3-D / side views of frames ---------------------------------------------------------------
def _as_xyz(p: np.ndarray) -> np.ndarray:
    if p.shape[1] == 3:
        return p.astype(float)
    # 2-D scenes are (x, z): put them in the x-z plane so the side view shows z up.
    return np.column_stack([p[:, 0], np.zeros(len(p)), p[:, 1]]).astype(float)


def _point_size(dx: float, extent: float, size: tuple[int, int], dim: int) -> float:
    """Particle diameter in pixels so neighbouring particles just touch at the default zoom."""
    px_per_m = min(size) / max(extent, 1e-12) * (0.85 if dim == 2 else 0.7)
    return float(np.clip(dx * px_per_m * 1.15, 2.0, 40.0))


def _domain_bounds(scene: dict[str, Any], frames: list[np.ndarray]) -> np.ndarray:
    """(xmin, xmax, ymin, ymax, zmin, zmax) of what the camera frames: the particles of all
    frames (the domain box of a terrain scene can be mostly empty sky)."""
    pts = np.concatenate(frames) if frames else np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    if not np.all(np.isfinite(lo)):
        dom = scene.get("domain", {})
        lo = _as_xyz(np.atleast_2d(dom.get("min", [0, 0, 0])))[0]
        hi = _as_xyz(np.atleast_2d(dom.get("max", [1, 1, 1])))[0]
    return np.column_stack([lo, hi]).ravel()


def _render_frame(
    pos: np.ndarray,
    speed: np.ndarray,
    kind: np.ndarray,
    *,
    time: float,
    dim: int,
    dx: float,
    bounds: np.ndarray,
    clim: tuple[float, float],
    size: tuple[int, int],
    title: str,
    camera: dict[str, Any],
    terrain: Any = None,
) -> np.ndarray:
    import pyvista as pv

    extent = float(np.max(bounds[1::2] - bounds[::2]))
    psize = _point_size(dx, extent, size, dim)
    fscale = min(size[0] / 1280, size[1] / 720)  # text scales with the picture
    pl = pv.Plotter(off_screen=True, window_size=list(size))
    try:
        pl.set_background(BACKGROUND[0], top=BACKGROUND[1])
        if terrain is not None:
            pl.add_mesh(
                terrain,
                color=TERRAIN_COLOR,
                smooth_shading=True,
                ambient=0.25,
                diffuse=0.8,
                specular=0.05,
            )
        for k, color in ((1, WALL_COLOR), (2, STRUCTURE_COLOR)):
            sel = kind == k
            if sel.any():
                # Spheres give the terrain a shaded, solid look without building a surface.
                pl.add_points(
                    pos[sel],
                    color=color,
                    point_size=psize,
                    render_points_as_spheres=True,
                    ambient=0.25,
                    diffuse=0.8,
                    specular=0.1,
                )
        water = kind == 0
        if water.any():
            cloud = pv.PolyData(pos[water])
            cloud["speed (m/s)"] = speed[water]
            pl.add_points(
                cloud,
                scalars="speed (m/s)",
                cmap=water_cmap(),
                clim=clim,
                point_size=psize,
                render_points_as_spheres=True,
                ambient=0.3,
                diffuse=0.8,
                specular=0.3,
                scalar_bar_args={
                    "title": "speed (m/s)",
                    "vertical": True,
                    "position_x": 0.88,
                    "position_y": 0.18,
                    "width": 0.06,
                    "height": 0.64,
                    "color": "black",
                    "fmt": "%.2g",
                    "n_labels": 5,
                    "title_font_size": max(8, round(18 * fscale)),
                    "label_font_size": max(7, round(15 * fscale)),
                },
            )
        pl.add_text(
            f"{title}   t = {time:.3g} s",
            position="upper_left",
            font_size=max(6, round(12 * fscale)),
            color="black",
        )
        # Axes in metres around the particles (both views).
        pl.show_bounds(
            bounds=list(bounds),
            xtitle="x (m)",
            ytitle="y (m)" if dim == 3 else "",
            ztitle="z (m)",
            color="black",
            font_size=max(6, round(10 * fscale)),
            location="outer",
            show_yaxis=dim == 3,
            show_ylabels=dim == 3,
            n_ylabels=3 if dim == 3 else 0,
            n_zlabels=3,
        )
        centre = 0.5 * (bounds[::2] + bounds[1::2])
        if dim == 2:
            pl.enable_parallel_projection()
            pl.camera_position = [
                (centre[0], centre[1] - 3 * extent, centre[2]),
                tuple(centre),
                (0, 0, 1),
            ]
        else:
            direction = np.asarray(camera.get("direction", (-0.9, -0.75, 0.8)), dtype=float)
            direction /= np.linalg.norm(direction)
            focal = np.asarray(camera.get("focal_point", centre), dtype=float)
            pl.camera_position = [tuple(focal + 3 * extent * direction), tuple(focal), (0, 0, 1)]
        pl.reset_camera(bounds=list(bounds))
        pl.camera.zoom(float(camera.get("zoom", 1.25 if dim == 2 else 1.05)))
        # Slide the view so the scene sits left of the colour bar.
        cam = pl.camera
        look = np.subtract(cam.focal_point, cam.position)
        right = np.cross(look, cam.up)
        right *= 0.07 * extent / max(float(np.linalg.norm(right)), 1e-30)
        cam.focal_point = tuple(np.add(cam.focal_point, right))
        cam.position = tuple(np.add(cam.position, right))
        img = pl.screenshot(None, return_img=True)
    finally:
        pl.close()
    return np.asarray(img)


def _terrain_surface(f: h5py.File) -> Any:
    """The ground as a shaded surface from `/inundation/terrain` (heights at the grid's cell
    centres), or None. Frames hold only walls near water, so on a terrain scene the dry land
    would otherwise be missing from the picture."""
    g = f.get("inundation")
    if g is None or "terrain" not in g:
        return None
    x, y, z = g["x"][()], g["y"][()], g["terrain"][()]
    if len(x) < 2 or len(y) < 2 or not np.isfinite(z).any():
        return None
    import pyvista as pv

    xx, yy = np.meshgrid(x, y)
    z = np.where(np.isfinite(z), z, np.nanmin(z))
    return pv.StructuredGrid(xx, yy, z)


def _side_walls(pos: np.ndarray, kind: np.ndarray, scene: dict[str, Any]) -> np.ndarray:
    """Wall particles beyond the domain's x or y sides or above its top: the numerical tank's
    side walls and lid. A 3-D view looks over and through them, so drawn they would hide the
    water; the floor below the domain and the terrain and structures inside it stay."""
    dom = scene.get("domain") or {}
    lo, hi = dom.get("min"), dom.get("max")
    if not lo or not hi or len(lo) != 3:
        return np.zeros(len(pos), dtype=bool)
    tol = 1e-9 * max(1.0, float(np.max(np.abs(hi))))
    outside = np.zeros(len(pos), dtype=bool)
    for axis in (0, 1):
        outside |= (pos[:, axis] < lo[axis] - tol) | (pos[:, axis] > hi[axis] + tol)
    outside |= pos[:, 2] > hi[2] + tol
    return outside & (kind != 0)


def _short(text: str, n: int = 72) -> str:
    return text if len(text) <= n else text[: n - 1].rstrip() + "…"


def render_frames(
    f: h5py.File, out_dir: Path, size: tuple[int, int], title: str | None = None
) -> list[Path]:
    frames = f.get("frames")
    if frames is None:
        return []
    scene = _scene(f)
    dim = int(np.asarray(f.attrs.get("dimensions", scene.get("dimensions", 3))))
    dx = float(np.asarray(f.attrs.get("dx", scene.get("dx", 1.0))))
    keys = [k for k in _frame_keys(frames) if "position" in frames[k]]
    data = []
    for k in keys:
        g = frames[k]
        pos = _as_xyz(g["position"][()])
        vel = g["velocity"][()] if "velocity" in g else np.zeros_like(pos)
        kind = g["kind"][()] if "kind" in g else np.zeros(len(pos), np.int8)
        speed = np.linalg.norm(vel, axis=1)
        if dim == 3:
            keep = ~_side_walls(pos, kind, scene)
            pos, speed, kind = pos[keep], speed[keep], kind[keep]
        data.append((float(g.attrs.get("time", 0.0)), pos, speed, kind))
    if not data:
        return []
    terrain = _terrain_surface(f) if dim == 3 else None
    clouds = [d[1] for d in data]
    if terrain is not None:
        clouds.append(np.asarray(terrain.points))
    bounds = _domain_bounds(scene, clouds)
    speeds = [s[kd == 0] for _, _, s, kd in data if (kd == 0).any()]
    vmax = max((float(np.nanmax(s)) for s in speeds), default=0.0)
    clim = (0.0, vmax if vmax > 0 else 1.0)
    camera = _camera_settings(scene)
    title = _short(title or scene.get("name", ""))
    out = []
    width = max(3, len(str(len(keys) - 1)))
    for k, (t, pos, speed, kind) in zip(keys, data, strict=True):
        img = _render_frame(
            pos,
            speed,
            kind,
            time=t,
            dim=dim,
            dx=dx,
            bounds=bounds,
            clim=clim,
            size=size,
            title=title,
            camera=camera,
            terrain=terrain,
        )
        name = f"frame_{int(k):0{width}d}.png" if k.isdigit() else f"frame_{k}.png"
        out.append(_save_png(img, out_dir / name))
    return out


# -- plan-view maps of the inundation grids ---------------------------------------------------
def _threshold_label(thr: float) -> str:
    cm = thr * 100
    return f"{round(cm)}cm" if abs(cm - round(cm)) < 1e-9 else f"{round(thr * 1000)}mm"


def _nice_length(span: float) -> float:
    """A round scale-bar length near a fifth of the map width (1, 2 or 5 times a power of 10)."""
    target = span / 5
    p = 10 ** math.floor(math.log10(target))
    return max(m * p for m in (1, 2, 5) if m * p <= target)


def _scale_bar(ax: Any, extent: tuple[float, float, float, float]) -> None:
    """A round-length bar in the lower left, sized in data units (metres)."""
    import matplotlib
    from matplotlib.font_manager import FontProperties
    from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

    length = _nice_length(extent[1] - extent[0])
    label = f"{length / 1000:g} km" if length >= 1000 else f"{length:g} m"
    bar = AnchoredSizeBar(
        ax.transData,
        length,
        label,
        "lower left",
        pad=0.4,
        borderpad=0.6,
        sep=4,
        frameon=True,
        size_vertical=0.012 * (extent[3] - extent[2]),
        fontproperties=FontProperties(size=matplotlib.rcParams["font.size"]),
    )
    bar.patch.set_alpha(0.8)
    ax.add_artist(bar)


def _hillshade(z: np.ndarray, spacing: float) -> np.ndarray:
    """Lambertian shade of the terrain lit from the north-west, in [0, 1]."""
    zz = np.nan_to_num(z, nan=float(np.nanmin(z)) if np.isfinite(z).any() else 0.0)
    gy, gx = np.gradient(zz, spacing)
    az, alt = math.radians(315.0), math.radians(45.0)
    lx, ly, lz = math.cos(alt) * math.sin(az), math.cos(alt) * math.cos(az), math.sin(alt)
    n = np.sqrt(gx**2 + gy**2 + 1.0)
    return np.clip((-gx * lx - gy * ly + lz) / n, 0.0, 1.0)


_PRODUCTS = {
    "max_depth": ("maximum depth", "m"),
    "max_speed": ("maximum speed", "m/s"),
    "max_momentum_flux": ("maximum momentum flux h u²", "m³/s²"),
}


def _map_layers(g: h5py.Group) -> list[tuple[str, str, str, np.ndarray]]:
    """(file stem, title, unit, data with NaN where dry)."""
    depth = g["max_depth"][()]
    thresholds = np.atleast_1d(g["thresholds"][()] if "thresholds" in g else g.attrs["thresholds"])
    dry = ~(depth > float(thresholds[0]))  # below the smallest threshold: not inundated
    layers = []
    for name, (title, unit) in _PRODUCTS.items():
        if name in g:
            layers.append((name, title, unit, np.where(dry, np.nan, g[name][()])))
    if "arrival_time" in g:
        arr = g["arrival_time"][()]
        for j, thr in enumerate(thresholds):
            label = _threshold_label(float(thr))
            layers.append(
                (f"arrival_time_{label}", f"arrival time (depth > {thr:g} m)", "s", arr[j])
            )
    return layers


def render_maps(
    f: h5py.File, out_dir: Path, size: tuple[int, int], title: str | None = None
) -> list[Path]:
    g = f.get("inundation")
    if g is None or "max_depth" not in g:
        return []
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    x, y = g["x"][()], g["y"][()]
    spacing = float(g.attrs.get("spacing", x[1] - x[0] if len(x) > 1 else 1.0))
    extent = (x[0] - spacing / 2, x[-1] + spacing / 2, y[0] - spacing / 2, y[-1] + spacing / 2)
    terrain = g["terrain"][()] if "terrain" in g else None
    title = _short(title or _scene(f).get("name", ""), 60)
    dpi = 100
    # Text scales with the picture, so small thumbnails stay legible and large ones balanced.
    font = float(np.clip(10.0 * min(size[0] / 1280, size[1] / 720), 5.0, 16.0))
    grid = _MapGrid(x, y, spacing, extent, terrain, title)
    out = []
    for stem, label, unit, data in _map_layers(g):
        with matplotlib.rc_context({"font.size": font}):
            img = _render_map(plt, grid, size, dpi, stem, label, unit, data)
        out.append(_save_png(img, out_dir / f"{stem}.png"))
    return out


@dataclass(frozen=True)
class _MapGrid:
    x: np.ndarray
    y: np.ndarray
    spacing: float
    extent: tuple[float, float, float, float]
    terrain: np.ndarray | None
    title: str


def _render_map(
    plt: Any,
    grid: _MapGrid,
    size: tuple[int, int],
    dpi: int,
    stem: str,
    label: str,
    unit: str,
    data: np.ndarray,
) -> np.ndarray:
    x, y, spacing, extent, terrain, title = (
        grid.x,
        grid.y,
        grid.spacing,
        grid.extent,
        grid.terrain,
        grid.title,
    )
    fig, ax = plt.subplots(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    try:
        if len(y) == 1:
            # 2-D scene: one row of cells, so a profile along x says more than a map.
            if stem.startswith("arrival"):
                # A time, not an amount: markers, and gaps where the water never came.
                ax.plot(x, data[0], "o-", color=WATER_COLORS[2], lw=1.5, ms=3)
            else:
                ax.plot(x, data[0], color=WATER_COLORS[2], lw=2)
                ax.fill_between(x, 0, np.nan_to_num(data[0]), color=WATER_COLORS[3], alpha=0.4)
            ax.set_xlim(extent[0], extent[1])
            ax.set_xlabel("x (m)")
            ax.set_ylabel(f"{label} ({unit})")
            ax.grid(alpha=0.3)
        else:
            if terrain is not None and np.isfinite(terrain).any():
                ax.imshow(
                    _hillshade(terrain, spacing),
                    origin="lower",
                    extent=extent,
                    cmap="gray",
                    vmin=0,
                    vmax=1,
                    alpha=0.6,
                    interpolation="nearest",
                )
            cmap = "viridis_r" if stem.startswith("arrival") else water_cmap().reversed()
            if stem == "max_momentum_flux":
                cmap = "magma_r"
            finite = data[np.isfinite(data)]
            vmax = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
            im = ax.imshow(
                np.ma.masked_invalid(data),
                origin="lower",
                extent=extent,
                cmap=cmap,
                vmin=0.0,
                vmax=vmax,
                interpolation="nearest",
            )
            # A colour bar as tall as the map, whatever the map's aspect ratio.
            from mpl_toolkits.axes_grid1 import make_axes_locatable

            cax = make_axes_locatable(ax).append_axes("right", size="3%", pad=0.15)
            cb = fig.colorbar(im, cax=cax)
            cb.set_label(f"{label} ({unit})")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
            ax.set_aspect("equal")
            ax.set_xlim(extent[0], extent[1])
            ax.set_ylim(extent[2], extent[3])
            _scale_bar(ax, extent)
        if not np.isfinite(data).any():
            ax.text(
                0.5,
                0.5,
                "not reached anywhere",
                transform=ax.transAxes,
                ha="center",
                va="center",
                color="0.35",
                fontsize="large",
            )
        ax.set_title(f"{title}: {label}" if title else label)
        fig.tight_layout()
        fig.canvas.draw()
        img = np.asarray(fig.canvas.buffer_rgba())[..., :3]
    finally:
        plt.close(fig)
    return img


def _write_gif(frames: list[Path], path: Path, fps: float = 4.0) -> Path:
    import imageio.v3 as iio

    imgs = [iio.imread(p) for p in frames]
    return _atomic(
        path, lambda tmp: iio.imwrite(tmp, imgs, extension=".gif", duration=1000 / fps, loop=0)
    )


def render_images(
    h5_path: str | Path,
    out_dir: str | Path,
    *,
    size: tuple[int, int] = (1280, 720),
    frames: bool = True,
    maps: bool = True,
    animation: bool = False,
) -> list[Path]:
    """Render every frame and inundation map of `h5_path` into `out_dir` as PNG; with
    `animation`, also `frames.gif`. Returns the paths written, frames first."""
    out_dir = Path(out_dir)
    size = (int(size[0]), int(size[1]))
    written: list[Path] = []
    with h5py.File(h5_path, "r") as f:
        if frames:
            written += render_frames(f, out_dir, size)
        if maps:
            written += render_maps(f, out_dir, size)
    frame_pngs = [p for p in written if p.name.startswith("frame_")]
    if animation and len(frame_pngs) > 1:
        written.append(_write_gif(frame_pngs, out_dir / "frames.gif"))
    return written
