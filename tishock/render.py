"""Pictures of a run: off-screen pyvista maps of the 2D slab and matplotlib plots.

Maps bin the particles onto a regular image grid first (:func:`bin_to_image`: numpy bincount, a
fraction of a second for millions of particles) and draw that image, not the particles, so a
2.4 M particle frame renders in seconds. Rendering needs no display: without ``DISPLAY`` the VTK
window is chosen by :func:`offscreen_backend` (EGL, else OSMesa; one of them must be installed).

Also the line plots: fronts, profiles, x-t diagrams, wave speeds against the paper, and the
ablator drive (profiles, spot map, ring comparison). The command ``tishock render RUN_DIR``
(tishock.commands.render) renders a finished run again.
"""

from __future__ import annotations

import functools
import math
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyvista as pv
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.image import imsave

from tishock import ablator, diagnostics, io

#: Colours of the tracked fronts on a map (chosen to be absent from the diverging colour maps).
FRONT_COLORS = {"elastic": "lime", "plastic": "magenta"}
#: Colours for fronts of other names, in order.
EXTRA_FRONT_COLORS = ("cyan", "yellow", "orange")
#: Colour of pixels no particle falls in.
NAN_COLOR = "lightgrey"
#: fronts.csv rows match a frame when their times differ by less than this (ns).
FRONT_TIME_TOL_NS = 1e-3
#: The longer side of the map on screen, in pixels.
MAP_LONG_SIDE_PX = 1000
#: Margins around the map in the PNG, pixels: room for the rulers, title and colour bar.
MARGIN_PX = {"left": 90, "right": 190, "top": 50, "bottom": 70}
#: Largest binned image allowed (pixels), so a tiny pixel_um fails clearly instead of swapping.
MAX_IMAGE_PIXELS = 50_000_000
#: The environment variable VTK reads (when it creates a window) to pick its OpenGL window class.
VTK_WINDOW_ENV = "VTK_DEFAULT_OPENGL_WINDOW"

_PROBE = """
import vtkmodules.vtkRenderingOpenGL2
from vtkmodules.vtkRenderingCore import vtkRenderWindow
w = vtkRenderWindow()
w.SetOffScreenRendering(1)
w.SetSize(8, 8)
w.Render()
print("TISHOCK_VTK_WINDOW", w.GetClassName())
"""


@functools.lru_cache(maxsize=None)
def offscreen_backend() -> str:
    """The VTK window class this process renders with, checked once per process.

    With ``DISPLAY`` set, VTK's own choice (X) stands. Without it, and unless the user set
    ``VTK_DEFAULT_OPENGL_WINDOW``, EGL is asked for first; VTK falls back to OSMesa by itself. A
    subprocess tries to render first, because VTK crashes the process (segmentation fault) when no
    OpenGL library works; the class it ended up with is then set for this process, which spares the
    failed attempts and their warnings. Raises RuntimeError with what to install when none works.
    """
    if os.environ.get("DISPLAY"):
        return "X (DISPLAY=" + os.environ["DISPLAY"] + ")"
    user_choice = VTK_WINDOW_ENV in os.environ
    env = dict(os.environ)
    env.setdefault(VTK_WINDOW_ENV, "vtkEGLRenderWindow")
    probe = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True,
                           timeout=300)
    found = [line.split()[1] for line in probe.stdout.splitlines() if line.startswith("TISHOCK_VTK_WINDOW")]
    if probe.returncode != 0 or not found:
        raise RuntimeError(
            "VTK cannot render off screen here (no DISPLAY, and neither EGL nor OSMesa works; the test "
            f"window exited with status {probe.returncode}). On Debian/Ubuntu install one of: "
            "`apt-get install -y libosmesa6` or `apt-get install -y libegl1 libgl1-mesa-dri`. "
            f"VTK said: {probe.stderr.strip()[-800:]}")
    if not user_choice:
        os.environ[VTK_WINDOW_ENV] = found[0]
    return found[0]


# ---------------------------------------------------------------------------------------------
# binning


def check_extent(extent_um, name: str = "extent_um") -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) as floats, after checking they are finite with x0 < x1 and y0 < y1."""
    try:
        x0, x1, y0, y1 = (float(v) for v in extent_um)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={extent_um!r} is not allowed; give four numbers (x0, x1, y0, y1) in um") from None
    if not all(math.isfinite(v) for v in (x0, x1, y0, y1)) or not (x0 < x1 and y0 < y1):
        raise ValueError(f"{name}={extent_um!r} is not allowed; it needs finite x0 < x1 and y0 < y1 (um)")
    return x0, x1, y0, y1


def image_shape(extent_um, pixel_um: float) -> tuple[int, int]:
    """(ny, nx): pixels of `pixel_um` needed to cover the extent (the last row/column may overhang)."""
    x0, x1, y0, y1 = check_extent(extent_um)
    try:
        ok = math.isfinite(float(pixel_um)) and float(pixel_um) > 0
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"pixel_um={pixel_um!r} is not allowed; it must be a number > 0 (um)")
    nx = max(1, math.ceil((x1 - x0) / pixel_um - 1e-9))
    ny = max(1, math.ceil((y1 - y0) / pixel_um - 1e-9))
    if nx * ny > MAX_IMAGE_PIXELS:
        raise ValueError(f"pixel_um={pixel_um!r} is not allowed for this extent: it needs {nx} x {ny} pixels, "
                         f"more than {MAX_IMAGE_PIXELS}; give a larger pixel_um")
    return ny, nx


def bin_to_image(x_um, y_um, values, extent_um, pixel_um: float) -> np.ndarray:
    """Mean of `values` over the particles in each pixel of a regular grid.

    Pixel (iy, ix) covers x in [x0 + ix p, x0 + (ix+1) p) and y in [y0 + iy p, y0 + (iy+1) p)
    (p = pixel_um; row 0 at y0, the bottom); particles on x1 or y1 go to the last column or row,
    particles outside the extent are dropped. Returns float64 (ny, nx); NaN where no particle falls.
    """
    x0, x1, y0, y1 = check_extent(extent_um)
    ny, nx = image_shape(extent_um, pixel_um)
    x = np.asarray(x_um, dtype=np.float64)
    y = np.asarray(y_um, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if not (x.shape == y.shape == v.shape and x.ndim == 1):
        raise ValueError(f"bin_to_image: x_um, y_um and values must be 1D of one length; got shapes "
                         f"{x.shape}, {y.shape}, {v.shape}")
    keep = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
    ix = np.minimum(((x[keep] - x0) / pixel_um).astype(np.int64), nx - 1)
    iy = np.minimum(((y[keep] - y0) / pixel_um).astype(np.int64), ny - 1)
    flat = iy * nx + ix
    count = np.bincount(flat, minlength=nx * ny)
    total = np.bincount(flat, weights=v[keep], minlength=nx * ny)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (total / count).reshape(ny, nx)


def default_pixel_um(x_um, y_um, extent_um) -> float:
    """Two mean spacings of the particles inside the extent (so nearly every pixel holds one), and
    no finer than 1/2000 of the longer side."""
    x0, x1, y0, y1 = check_extent(extent_um)
    x = np.asarray(x_um)
    y = np.asarray(y_um)
    inside = int(np.count_nonzero((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)))
    spacing = math.sqrt((x1 - x0) * (y1 - y0) / max(inside, 1))
    return max(2.0 * spacing, max(x1 - x0, y1 - y0) / 2000.0)


def default_clim(images) -> tuple[float, float]:
    """Colour range of one or more images: symmetric about 0 (+-99.5th percentile of |v|) when
    the values have both signs (strain rate, stress), else (min, max)."""
    v = np.concatenate([np.ravel(im) for im in images])
    v = v[np.isfinite(v)]
    if len(v) == 0:
        raise ValueError("no particle inside the extent: nothing to set a colour range from")
    lo, hi = float(v.min()), float(v.max())
    if lo < 0 < hi:
        lim = float(np.percentile(np.abs(v), 99.5))
        lo, hi = -lim, lim
    if not hi > lo:
        lo, hi = lo - 0.5, lo + 0.5
    return lo, hi


# ---------------------------------------------------------------------------------------------
# maps (pyvista)


@dataclass(frozen=True)
class MapLayout:
    """Where the map lies in the PNG: the world (um) window and its pixel scale (square pixels)."""

    width_px: int
    height_px: int
    um_per_px: float
    left_um: float  # world x at the left edge of the picture
    top_um: float  # world y at the top edge of the picture

    def pixel(self, x_um: float, y_um: float) -> tuple[float, float]:
        """(column, row) in the PNG (row 0 at the top) of the world point (x_um, y_um)."""
        return (x_um - self.left_um) / self.um_per_px, (self.top_um - y_um) / self.um_per_px


def map_layout(extent_um) -> MapLayout:
    """The picture around an extent: its longer side MAP_LONG_SIDE_PX, plus MARGIN_PX."""
    x0, x1, y0, y1 = check_extent(extent_um)
    s = max(x1 - x0, y1 - y0) / MAP_LONG_SIDE_PX
    w = MARGIN_PX["left"] + math.ceil((x1 - x0) / s) + MARGIN_PX["right"]
    h = MARGIN_PX["bottom"] + math.ceil((y1 - y0) / s) + MARGIN_PX["top"]
    return MapLayout(width_px=w, height_px=h, um_per_px=s, left_um=x0 - MARGIN_PX["left"] * s,
                     top_um=y0 - MARGIN_PX["bottom"] * s + h * s)


def _front_polylines(fronts, x0: float, x1: float):
    """(name, points (m, 3)) of each front that exists: a number y is a horizontal line from x0 to
    x1, a pair (x_um array, y_um array) a polyline; None or NaN means no front."""
    out = []
    for name, front in (fronts or {}).items():
        if front is None:
            continue
        if np.ndim(front) == 0:
            y = float(front)
            if math.isfinite(y):
                out.append((name, np.array([[x0, y, 0.0], [x1, y, 0.0]])))
            continue
        try:
            fx, fy = (np.asarray(a, dtype=np.float64) for a in front)
        except (TypeError, ValueError):
            raise ValueError(f"fronts[{name!r}] is not allowed; give a y in um, None, or a pair "
                             "(x_um array, y_um array)") from None
        if fx.shape != fy.shape or fx.ndim != 1:
            raise ValueError(f"fronts[{name!r}]: x and y arrays of shapes {fx.shape} and {fy.shape}; "
                             "they must be 1D of one length")
        ok = np.isfinite(fx) & np.isfinite(fy)
        if ok.sum() >= 2:
            out.append((name, np.column_stack([fx[ok], fy[ok], np.zeros(ok.sum())])))
    return out


#: the map's axis titles by geometry: the planar slab's x, y; the round spot's r (mirrored about
#: the axis) and z
AXIS_TITLES = {"planar": ("x (um)", "y (um)"), "rz": ("r (um)", "z (um)")}


def _render_image(path, image, extent_um, pixel_um, fronts, clim, cmap, title, label,
                  geometry: str = "planar") -> MapLayout:
    """Draw a binned image (row 0 at y0) with its colour bar, rulers and fronts; write the PNG."""
    offscreen_backend()
    x0, x1, y0, y1 = check_extent(extent_um)
    ny, nx = image.shape
    lay = map_layout(extent_um)
    s = lay.um_per_px
    plotter = pv.Plotter(off_screen=True, window_size=(lay.width_px, lay.height_px))
    try:
        plotter.set_background("white")
        grid = pv.ImageData(dimensions=(nx + 1, ny + 1, 1), spacing=(pixel_um, pixel_um, 1.0), origin=(x0, y0, 0.0))
        grid.cell_data[label] = np.ascontiguousarray(image, dtype=np.float64).ravel()
        map_h = lay.height_px - MARGIN_PX["bottom"] - MARGIN_PX["top"]
        right_x = 1.0 - (MARGIN_PX["right"] - 20) / lay.width_px  # the right margin, normalised
        bar = {"title": label, "vertical": True, "color": "black", "fmt": "%.3g", "n_labels": 5,
               "position_x": right_x, "position_y": (MARGIN_PX["bottom"] + 0.3 * map_h) / lay.height_px,
               "width": 50 / lay.width_px, "height": 0.65 * map_h / lay.height_px, "italic": False,
               "bold": False}
        plotter.add_mesh(grid, scalars=label, cmap=cmap, clim=clim, nan_color=NAN_COLOR, lighting=False,
                         scalar_bar_args=bar)
        lift = 1e-3 * max(x1 - x0, y1 - y0)  # fronts just in front of the map
        palette = iter(EXTRA_FRONT_COLORS)
        legend = []
        for name, pts in _front_polylines(fronts, x0, x1):
            color = FRONT_COLORS.get(name) or next(palette, "black")
            pts = pts + [0.0, 0.0, lift]
            plotter.add_mesh(pv.lines_from_points(pts), color=color, line_width=3, lighting=False)
            legend.append([name, color])
        if legend:  # in the right margin, under the colour bar
            box = plotter.add_legend(legend, bcolor=(0.85, 0.85, 0.85), border=False)
            box.SetPosition(right_x, MARGIN_PX["bottom"] / lay.height_px)
            box.SetPosition2(150 / lay.width_px, min(0.25 * map_h, 22 * len(legend)) / lay.height_px)
        fmt = _tick_format(max(x1 - x0, y1 - y0))
        xr = plotter.add_ruler([x0, y0 - 10 * s, 0.0], [x1, y0 - 10 * s, 0.0], title=AXIS_TITLES[geometry][0],
                               label_color="black", tick_color="black", number_labels=6, label_format=fmt)
        xr.SetRange(x0, x1)
        yr = plotter.add_ruler([x0 - 10 * s, y1, 0.0], [x0 - 10 * s, y0, 0.0], title="",
                               label_color="black", tick_color="black", number_labels=5, label_format=fmt)
        yr.SetRange(y1, y0)
        plotter.add_text(AXIS_TITLES[geometry][1], position=(10, lay.height_px - MARGIN_PX["top"] + 12), font_size=9,
                         color="black")
        for ruler in (xr, yr):
            for prop in (ruler.GetTitleTextProperty(), ruler.GetLabelTextProperty()):
                prop.SetColor(0.0, 0.0, 0.0)
                prop.SetItalic(False)
                prop.SetBold(False)
        if title:
            plotter.add_text(title, position="upper_edge", font_size=12, color="black")
        cam = plotter.camera
        cam.parallel_projection = True
        cx = lay.left_um + 0.5 * lay.width_px * s
        cy = lay.top_um - 0.5 * lay.height_px * s
        cam.focal_point = (cx, cy, 0.0)
        cam.position = (cx, cy, 10.0 * max(x1 - x0, y1 - y0))
        cam.up = (0.0, 1.0, 0.0)
        cam.parallel_scale = 0.5 * lay.height_px * s
        plotter.renderer.ResetCameraClippingRange()
        picture = plotter.screenshot(return_img=True)
    finally:
        plotter.close()
    with io.atomic_path(path) as tmp:
        imsave(tmp, picture, format="png")
    return lay


def _tick_format(span_um: float) -> str:
    """printf format for ruler labels with about three significant digits over `span_um`."""
    return f"%.{max(0, 2 - math.floor(math.log10(span_um)))}f"


def render_map(path, x_um, y_um, values, fronts=None, extent_um=None, pixel_um=None, clim=None,
               cmap="RdBu_r", title=None, label="theta_dot (1/ns)") -> MapLayout:
    """Write a PNG map of particle `values` at (x_um, y_um), binned onto pixels of `pixel_um`.

    extent_um (x0, x1, y0, y1): the window (a crop), default the particles' bounds; pixel_um
    default :func:`default_pixel_um`; clim (lo, hi) default :func:`default_clim`. `fronts` maps a
    name ("elastic", "plastic", ...) to a y in um (a horizontal line), a pair (x_um, y_um) of arrays
    (a polyline), or None/NaN (not drawn). Rendered off screen; returns the picture's layout.
    """
    x = np.asarray(x_um, dtype=np.float64)
    y = np.asarray(y_um, dtype=np.float64)
    if extent_um is None:
        if len(x) == 0:
            raise ValueError("render_map: no particles (x_um is empty) and no extent_um")
        extent_um = (x.min(), x.max(), y.min(), y.max())
    extent_um = check_extent(extent_um)
    if pixel_um is None:
        pixel_um = default_pixel_um(x, y, extent_um)
    image = bin_to_image(x, y, values, extent_um, pixel_um)
    clim = default_clim([image]) if clim is None else _check_clim(clim)
    return _render_image(path, image, extent_um, pixel_um, fronts, clim, cmap, title, label)


def _check_clim(clim) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in clim)
    except (TypeError, ValueError):
        raise ValueError(f"clim={clim!r} is not allowed; give two numbers (lo, hi)") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"clim={clim!r} is not allowed; it needs finite lo < hi")
    return lo, hi


def fronts_at(fronts: dict[str, np.ndarray], t_ns: float) -> dict[str, float]:
    """{"elastic": y, "plastic": y} (um, NaN where absent) of the fronts.csv row at time t_ns
    (nearest row within FRONT_TIME_TOL_NS); empty when no row is that close."""
    t = fronts["t_ns"]
    if len(t) == 0:
        return {}
    k = int(np.argmin(np.abs(t - t_ns)))
    if abs(t[k] - t_ns) > FRONT_TIME_TOL_NS:
        return {}
    return {"elastic": float(fronts["y_elastic_um"][k]), "plastic": float(fronts["y_plastic_um"][k])}


def frame_map_data(points, data, field: str, frame):
    """(x_um, y_um, values) of the material (non-piston) particles of a 2D frame."""
    if field not in data:
        scalars = sorted(k for k, v in data.items() if np.ndim(v) == 1)
        raise ValueError(f"field={field!r} is not in {frame}; choose one of {scalars}")
    values = np.asarray(data[field])
    if values.ndim != 1:
        scalars = sorted(k for k, v in data.items() if np.ndim(v) == 1)
        raise ValueError(f"field={field!r} has {values.shape[1]} components; a map needs one of {scalars}")
    if np.ptp(points[:, 1]) == 0:
        raise ValueError(f"{frame} is a 1D frame (all y = 0): maps are for 2D runs; plot 1D runs with plot_xt")
    keep = np.asarray(data["piston"]) == 0 if "piston" in data else np.ones(len(values), dtype=bool)
    return points[keep, 0], points[keep, 1], values[keep].astype(np.float64)


def mirrored(x, y, v, plane_x_um: float, field: str):
    """The half slab and its mirror image in the symmetry plane x = plane_x_um: the whole spot."""
    sign = -1.0 if field in io.MIRROR_ODD_FIELDS else 1.0
    return np.concatenate([x, 2.0 * plane_x_um - x]), np.concatenate([y, y]), np.concatenate([v, sign * v])


def render_run(run_dir, field: str = "theta_dot_per_ns", clim=None, crop=None, pixel_um=None,
               cmap: str = "RdBu_r") -> list[Path]:
    """Render every frame listed in ``run_dir/frames.pvd`` to ``run_dir/renders/<field>_NNNN.png``.

    Maps the material particles (the piston layer left out) of each frame over its bounds or over
    `crop` (x0, x1, y0, y1) um, all frames at one pixel size (`pixel_um`, default from the first
    frame) and one colour range (`clim`, default from all frames). Fronts come from
    ``run_dir/fronts.csv`` when it exists. Returns the PNG paths.
    """
    run_dir = Path(run_dir)
    frames = io.read_pvd(run_dir)
    plane = io.mirror_plane_x_um(run_dir)
    geometry = io.run_geometry(run_dir)
    if not frames:
        raise ValueError(f"run_dir={str(run_dir)!r}: no frames listed (is there a frames.pvd?)")
    if crop is not None:
        crop = check_extent(crop, "crop")
    clim = None if clim is None else _check_clim(clim)
    front_file = run_dir / "fronts.csv"
    fronts = io.read_fronts(front_file) if front_file.exists() else None
    binned = []
    for t_ns, frame in frames:
        points, data = io.read_frame(frame)
        x, y, v = frame_map_data(points, data, field, frame)
        if plane is not None:
            x, y, v = mirrored(x, y, v, plane, field)
        extent = crop or check_extent((x.min(), x.max(), y.min(), y.max()), f"bounds of {frame}")
        if pixel_um is None:
            pixel_um = default_pixel_um(x, y, extent)
        binned.append((t_ns, io.frame_index(frame), extent, bin_to_image(x, y, v, extent, pixel_um)))
    if clim is None:
        clim = default_clim([b[3] for b in binned])
    out = []
    for t_ns, index, extent, image in binned:
        png = run_dir / "renders" / f"{field}_{index:04d}.png"
        _render_image(png, image, extent, pixel_um, fronts_at(fronts, t_ns) if fronts else None, clim, cmap,
                      f"t = {t_ns:.4g} ns" + (", rz (round spot), mirrored about the axis" if geometry == "rz" else ""),
                      field, geometry)
        out.append(png)
    return out


# ---------------------------------------------------------------------------------------------
# plots (matplotlib, no pyplot state)


def _figure(width_in: float, height_in: float) -> Figure:
    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path) -> Path:
    with io.atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120)
    return Path(path)


def _time_colors(n: int):
    """n colours from dark (early) to light (late)."""
    return colormaps["viridis"](np.linspace(0.0, 0.9, n))


def plot_profiles(path, profiles) -> Path:
    """Four panels -- rho, u, P, sigma_yy against y -- one line per time.

    profiles: list of (t_ns, :class:`tishock.diagnostics.Profile`). Writes a PNG.
    """
    if not profiles:
        raise ValueError("plot_profiles: profiles is empty; give a list of (t_ns, Profile)")
    panels = [("rho_gcc", "rho (g/cm^3)"), ("u_kms", "u (km/s)"), ("P_GPa", "P (GPa)"),
              ("sigma_yy_GPa", "sigma_yy (GPa), tension > 0")]
    fig = _figure(10, 7)
    axes = fig.subplots(2, 2, sharex=True).ravel()
    colors = _time_colors(len(profiles))
    for (t_ns, prof), color in zip(profiles, colors):
        for ax, (attr, _) in zip(axes, panels):
            ax.plot(prof.y_um, getattr(prof, attr), color=color, lw=1.0, label=f"t = {t_ns:.4g} ns")
    for ax, (_, ylabel) in zip(axes, panels):
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    for ax in axes[2:]:
        ax.set_xlabel("y (um)")
    axes[0].legend(fontsize="small")
    return _save(fig, path)


def plot_xt(path, t_ns, y_um, values, label: str) -> Path:
    """An x-t diagram: 1D profiles (positions y_um[k] with values[k] at time t_ns[k]) interpolated
    onto one regular position grid and drawn with pcolormesh (position across, time up); blank
    where a profile does not reach. Writes a PNG."""
    t = np.asarray(t_ns, dtype=np.float64)
    if t.ndim != 1 or len(t) < 2 or len(y_um) != len(t) or len(values) != len(t):
        raise ValueError(f"plot_xt: t_ns, y_um and values must be sequences of one length >= 2; got "
                         f"{np.shape(t_ns)}, {len(y_um)}, {len(values)}")
    order = np.argsort(t, kind="stable")
    if np.any(np.diff(t[order]) <= 0):
        raise ValueError(f"plot_xt: t_ns={t.tolist()} has repeated times; each profile needs its own time")
    ys = [np.asarray(y_um[k], dtype=np.float64) for k in order]
    vs = [np.asarray(values[k], dtype=np.float64) for k in order]
    for k, (y, v) in zip(order, zip(ys, vs)):
        if y.shape != v.shape or y.ndim != 1 or len(y) < 2:
            raise ValueError(f"plot_xt: profile {k} has y_um of shape {y.shape} and values of shape {v.shape}; "
                             "they must be 1D of one length >= 2")
    grid = np.linspace(min(y.min() for y in ys), max(y.max() for y in ys), min(max(len(y) for y in ys), 4000))
    Z = np.empty((len(ys), len(grid)))
    for row, (y, v) in enumerate(zip(ys, vs)):
        s = np.argsort(y, kind="stable")
        Z[row] = np.interp(grid, y[s], v[s], left=np.nan, right=np.nan)
    fig = _figure(8, 5)
    ax = fig.subplots()
    mesh = ax.pcolormesh(grid, t[order], np.ma.masked_invalid(Z), shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=label)
    ax.set_xlabel("x (um)")
    ax.set_ylabel("t (ns)")
    return _save(fig, path)


def _as_float_array(seq, name: str) -> np.ndarray:
    """Floats with None as NaN (a front that does not exist at that time)."""
    try:
        return np.array([np.nan if v is None else float(v) for v in seq], dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={seq!r} is not allowed; give numbers (um or ns), None where absent") from None


def plot_fronts(path, t_ns, y_elastic_um, y_plastic_um, experiment=None) -> Path:
    """Elastic and plastic front positions (um) against time (ns), with the fitted speeds
    (:func:`tishock.diagnostics.fit_speed`) in the legend; None/NaN where a front does not exist.

    experiment: optional measured points, a dict with "t_ns" and "y_elastic_um" and/or
    "y_plastic_um", drawn as open markers. Writes a PNG.
    """
    t = _as_float_array(t_ns, "t_ns")
    series = {"elastic": _as_float_array(y_elastic_um, "y_elastic_um"),
              "plastic": _as_float_array(y_plastic_um, "y_plastic_um")}
    for name, y in series.items():
        if y.shape != t.shape:
            raise ValueError(f"plot_fronts: y_{name}_um has {len(y)} values for {len(t)} times")
    fig = _figure(7, 5)
    ax = fig.subplots()
    colors = {"elastic": "tab:green", "plastic": "tab:purple"}
    for name, y in series.items():
        ok = np.isfinite(t) & np.isfinite(y)
        label = f"{name} front"
        if ok.sum() >= 2:
            speed, err = diagnostics.fit_speed(t[ok], y[ok])
            label += f" ({speed:.3g} km/s)" if not math.isfinite(err) else f" ({speed:.3g} +- {err:.1g} km/s)"
        ax.plot(t[ok], y[ok], "o-", ms=3, color=colors[name], label=label)
    if experiment is not None:
        allowed = {"t_ns", "y_elastic_um", "y_plastic_um"}
        unknown = set(experiment) - allowed
        if unknown or "t_ns" not in experiment:
            raise ValueError(f"experiment keys {sorted(experiment)} are not allowed; give t_ns and "
                             "y_elastic_um and/or y_plastic_um")
        te = _as_float_array(experiment["t_ns"], "experiment['t_ns']")
        for name in series:
            key = f"y_{name}_um"
            if key in experiment:
                ye = _as_float_array(experiment[key], f"experiment[{key!r}]")
                if ye.shape != te.shape:
                    raise ValueError(f"experiment[{key!r}] has {len(ye)} values for {len(te)} times")
                ax.plot(te, ye, "s", mfc="none", color=colors[name], label=f"{name} (experiment)")
    ax.set_xlabel("t (ns)")
    ax.set_ylabel("front position y (um)")
    ax.grid(alpha=0.3)
    ax.legend()
    return _save(fig, path)


# ---------------------------------------------------------------------------------------------
# command


def _map(fig, ax, x, y, v, xlabel, ylabel, title):
    mesh = ax.pcolormesh(x, y, v, shading="auto", cmap="inferno")
    fig.colorbar(mesh, ax=ax, label="v_P, km/s")
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)


def plot_drive_profiles(table, path, method: str = "arrival", t_ns=None) -> None:
    """(a) the table's v_P(t) for each intensity; (b) the interpolated v_P(t, I), 0 <= I <= I_max."""
    t = ablator.default_t_ns(table) if t_ns is None else np.asarray(t_ns, dtype=float)
    I = np.linspace(0.0, table.I_range_W_cm2[1], 256)
    fig = _figure(12, 4.5)
    ax = fig.subplots(1, 2, squeeze=False)
    for I_k, t_k, v_k in zip(table.I_W_cm2, table.t_ns, table.v_kms):
        ax[0, 0].plot(t_k, v_k, label=f"{I_k:.3g}")
    ax[0, 0].set(xlabel="t, ns", ylabel="v_P, km/s", title="(a) table profiles v_P(t)")
    ax[0, 0].legend(title="I, W/cm^2", fontsize="small")
    v = ablator.interface_velocity_kms(table, t[None, :], I[:, None], method)
    _map(fig, ax[0, 1], t, I, v, "t, ns", "I, W/cm^2", f"(b) v_P(t, I), {method}")
    _save(fig, path)


def plot_spot_map(table, I0, path, method: str = "arrival", x_um=None, t_ns=None,
                  R0_um: float = 125.0) -> None:
    """The piston map v_P(x, t) across the spot for peak intensity I0 (W/cm^2)."""
    x = ablator.default_x_um() if x_um is None else np.asarray(x_um, dtype=float)
    t = ablator.default_t_ns(table) if t_ns is None else np.asarray(t_ns, dtype=float)
    fig = _figure(7, 4.5)
    ax = fig.subplots(1, 1, squeeze=False)
    v = ablator.piston_velocity_map(table, x, t, I0, method, R0_um)
    _map(fig, ax[0, 0], x, t, v.T, "x, um", "t, ns", f"v_P(x, t), I0 = {I0:.3g} W/cm^2, {method}")
    _save(fig, path)


def plot_ring_comparison(table, I0, path, x_um=None, t_ns=None,
                         R0_um: float = 125.0) -> dict:
    """Plain vs arrival-aligned at the spot edge: maps, v(t) at centre and ring, late load vs x.

    Returns {method: :func:`ring_metrics`} (``late_um`` arrays included).
    """
    x = ablator.default_x_um() if x_um is None else np.asarray(x_um, dtype=float)
    t = ablator.default_t_ns(table) if t_ns is None else np.asarray(t_ns, dtype=float)
    metrics = {m: ablator.ring_metrics(table, I0, m, x, t, R0_um) for m in ablator.METHODS}
    fig = _figure(12, 8)
    ax = fig.subplots(2, 2, squeeze=False)
    for col, m in enumerate(ablator.METHODS):
        v = ablator.piston_velocity_map(table, x, t, I0, m, R0_um)
        _map(fig, ax[0, col], x, t, v.T, "x, um", "t, ns", f"v_P(x, t), {m}")
        ax[0, col].axhline(metrics[m]["t_release_ns"], color="c", ls="--", lw=0.8)
        ring = int(np.argmin(np.abs(x - metrics[m]["x_ring_um"])))
        centre = int(np.argmin(np.abs(x)))
        ls = "-" if m == "arrival" else "--"
        ax[1, 0].plot(t, v[centre], ls, label=f"centre, {m}")
        ax[1, 0].plot(t, v[ring], ls, label=f"x = {x[ring]:.0f} um, {m}")
        ax[1, 1].plot(x, metrics[m]["late_um"], ls, label=m)
    ax[1, 0].set(xlabel="t, ns", ylabel="v_P, km/s", title="centre and ring")
    ax[1, 1].set(xlabel="x, um", ylabel="int v dt after the centre's release, um",
                 title="late load across the spot")
    for a in ax[1]:
        a.legend(fontsize="small")
    _save(fig, path)
    return metrics


def format_ring_metrics(m: dict) -> str:
    return (f"{m['method']:>7}: centre releases at {m['t_release_ns']:.2f} ns; ring at x = "
            f"{m['x_ring_um']:.0f} um (I = {m['I_ring_W_cm2']:.3g}): late displacement "
            f"{m['late_ring_um']:.3f} um vs {m['late_centre_um']:.3f} at the centre "
            f"({100 * m['ring_over_centre_total']:.1f} % of the centre's total "
            f"{m['total_centre_um']:.2f} um); slowest 10-90 % rise {m['max_rise_ns']:.3f} ns at "
            f"x = {m['x_max_rise_um']:.0f} um (I = {m['I_max_rise_W_cm2']:.3g})")


def plot_speeds(summary: dict, path) -> Path:
    """The run's elastic and plastic wave speeds against time, with the experiment's and the
    paper's SPH (tishock.report). Writes a PNG."""
    from tishock.report import experiment, paper_table1

    exp = experiment()
    fig = _figure(6, 4)
    ax = fig.add_subplot(111)
    pl = summary["speeds"]["plastic_kms"]
    if summary["speeds"]["elastic_kms"]:
        ax.axhline(summary["speeds"]["elastic_kms"], color="tab:red", label="run, elastic")
    if pl:
        ax.plot([t for t, _ in pl], [v for _, v in pl], "o-", color="tab:blue", label="run, plastic")
    ve, ee = exp[("elastic", "speed")]
    ax.errorbar([4, 12], [ve, ve], yerr=ee, fmt="s", color="tab:red", mfc="none", capsize=4, label="experiment, elastic")
    (v0, e0), (v1, e1) = exp[("plastic", "speed_start")], exp[("plastic", "speed_end")]
    ax.errorbar([5, 10], [v0, v1], yerr=[e0, e1], fmt="s", color="tab:blue", mfc="none", capsize=4,
                label="experiment, plastic")
    paper = paper_table1()
    ts = sorted(t for t, e in paper.items() if e["plastic"])
    ax.plot(ts, [paper[t]["plastic"]["V_kms"] for t in ts], "x--", color="gray", label="paper SPH, plastic")
    ax.set_xlabel("t (ns)")
    ax.set_ylabel("wave speed (km/s)")
    ax.legend(fontsize=7)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    return _save(fig, path)


def plot_free_surface(path, t_ns, u_fs_kms, summary: dict | None = None) -> Path:
    """The rear free surface's velocity against time, with the arrivals, the elastic step and the
    pullback minimum of :func:`tishock.diagnostics.free_surface_summary` marked. Writes a PNG."""
    fig = _figure(7, 4.5)
    ax = fig.subplots()
    ax.plot(t_ns, u_fs_kms, "-", color="tab:blue", lw=1.2, label="u_fs")
    summary = summary or {}
    for key, colour in (("elastic_arrival_ns", FRONT_COLORS["elastic"]), ("plastic_arrival_ns", FRONT_COLORS["plastic"])):
        if summary.get(key) is not None:
            ax.axvline(summary[key], color=colour, ls="--", lw=0.8, label=key.replace("_", " "))
    if summary.get("u_fs_elastic_kms") is not None:
        ax.axhline(summary["u_fs_elastic_kms"], color="0.5", ls=":", lw=0.8,
                   label=f"elastic step {summary['u_fs_elastic_kms']:.3g} km/s")
    if summary.get("pullback_ns") is not None:
        ax.plot([summary["pullback_ns"]], [summary["u_fs_pullback_kms"]], "v", color="tab:red",
                label=f"pullback {summary['delta_u_fs_kms']:.3g} km/s")
    ax.set_xlabel("t (ns)")
    ax.set_ylabel("free-surface velocity (km/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    return _save(fig, path)
