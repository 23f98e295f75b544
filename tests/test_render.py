"""Pictures: binning, off-screen pyvista maps (no display needed), render_run on a run folder, and
the matplotlib plots. Synthetic numpy data only; each picture is checked for content by its pixels."""

import os
import time

import numpy as np
import pytest
import pyvista as pv
from matplotlib.image import imread

from tishock import io, render
from tishock.commands import render as render_command
from tishock.diagnostics import Profile

LIME = np.array([0.0, 1.0, 0.0])


def picture(path) -> np.ndarray:
    """RGB floats in [0, 1], shape (rows, cols, 3)."""
    img = imread(path)
    return img[..., :3]


def assert_not_blank(img: np.ndarray, min_colors: int = 20):
    rgb = (img * 255).round().astype(np.int64).reshape(-1, 3)
    colors = np.unique(rgb[:, 0] << 16 | rgb[:, 1] << 8 | rgb[:, 2])
    assert len(colors) > min_colors, f"only {len(colors)} distinct colours"
    assert img.std() > 0.05, f"pixel std {img.std():.3g}: a blank picture"


def slab(nx: int = 160, ny: int = 60, width_um: float = 160.0, height_um: float = 60.0, t: float = 1.0):
    """Particles on a lattice with a strain-rate pulse travelling in +y (2D frame layout)."""
    gx, gy = np.meshgrid((np.arange(nx) + 0.5) * width_um / nx, (np.arange(ny) + 0.5) * height_um / ny)
    x, y = gx.ravel(), gy.ravel()
    theta = -4.0 * np.exp(-(((y - 20.0 * t) / 5.0) ** 2)) * (1 + 0.3 * np.cos(x / 15.0)) + 0.5 * np.sin(x / 9.0)
    return x, y, theta


def test_bin_to_image_known_means():
    x = np.array([0.5, 0.6, 2.5, 1.5, 3.0, 9.0, 0.1])
    y = np.array([0.5, 0.5, 0.5, 1.5, 2.0, 0.5, -1.0])  # (3.0, 2.0) sits on the far corner; last two outside
    v = np.array([1.0, 3.0, 5.0, 7.0, 9.0, 100.0, 100.0])
    img = render.bin_to_image(x, y, v, (0.0, 3.0, 0.0, 2.0), 1.0)
    assert img.shape == (2, 3)  # (ny, nx), row 0 at y0
    want = np.array([[2.0, np.nan, 5.0], [np.nan, 7.0, 9.0]])
    np.testing.assert_array_equal(img, want)


def test_bin_to_image_2_4M_particles():
    """The paper's slab size (2.4 M particles onto 0.5 um pixels): every pixel gets the mean of its
    own particles. (How fast belongs to the benchmark, not here.)"""
    rng = np.random.default_rng(1)
    n = 2_400_000
    x, y = rng.uniform(0, 630, n), rng.uniform(0, 240, n)
    values = np.floor(x / 0.5) + 1000 * np.floor(y / 0.5)  # constant inside each 0.5 um pixel
    img = render.bin_to_image(x, y, values, (0, 630, 0, 240), 0.5)
    assert img.shape == (480, 1260)
    iy, ix = np.mgrid[0:480, 0:1260]
    ok = np.isfinite(img)
    assert ok.mean() > 0.95
    np.testing.assert_array_equal(img[ok], (ix + 1000 * iy)[ok])


@pytest.mark.parametrize("extent, pixel, match", [
    ((1.0, 1.0, 0.0, 2.0), 0.5, "x0 < x1"),
    ((0.0, 1.0, 3.0, 2.0), 0.5, "y0 < y1"),
    ((0.0, 1.0, 0.0, 1.0), 0.0, "pixel_um=0.0"),
    ((0.0, 1.0, 0.0, 1.0), 1e-5, "more than"),
])
def test_bin_to_image_refuses_bad_grids(extent, pixel, match):
    with pytest.raises(ValueError, match=match):
        render.bin_to_image([0.5], [0.5], [1.0], extent, pixel)


#: VTK's OpenGL window classes that render without a display, and the X one (with DISPLAY set)
OFFSCREEN_WINDOWS = ("vtkEGLRenderWindow", "vtkOSMesaOpenGLRenderWindow")
X_WINDOW = "vtkXOpenGLRenderWindow"


def test_offscreen_backend_found():
    """offscreen_backend() names a window class VTK renders off screen with, and this process does
    render with it: a red plane on black, drawn into a 120 x 80 window, comes back as a 120 x 80
    picture, red in the middle and black at the edge."""
    name = render.offscreen_backend()
    print(f"\nVTK renders with: {name}")
    with_display = bool(os.environ.get("DISPLAY"))
    if with_display:
        assert name == f"X (DISPLAY={os.environ['DISPLAY']})"
    else:
        assert name in OFFSCREEN_WINDOWS
    plotter = pv.Plotter(off_screen=True, window_size=(120, 80))
    try:
        plotter.set_background("black")
        plotter.add_mesh(pv.Plane(i_size=10.0, j_size=10.0), color="red", lighting=False)
        plotter.view_xy()
        img = plotter.screenshot(return_img=True)
        window = plotter.ren_win.GetClassName()
    finally:
        plotter.close()
    assert window == (X_WINDOW if with_display else name)  # the class found is the one this process uses
    assert img.shape == (80, 120, 3)
    assert tuple(img[40, 60]) == (255, 0, 0)  # the plane, unlit: pure red
    assert tuple(img[40, 1]) == (0, 0, 0)  # the background beside it (the plane is fitted to the height)


def test_render_map_is_not_blank_and_draws_fronts(tmp_path):
    x, y, theta = slab()
    png = tmp_path / "map.png"
    lay = render.render_map(png, x, y, theta, fronts={"elastic": 40.0, "plastic": None}, title="t = 1 ns")
    img = picture(png)
    assert img.shape[:2] == (lay.height_px, lay.width_px)
    assert_not_blank(img)
    # the elastic front: lime pixels along the row of y = 40 um across the map
    col0, row = lay.pixel(x.min(), 40.0)
    col1, _ = lay.pixel(x.max(), 40.0)
    band = img[int(round(row)) - 2: int(round(row)) + 3, int(col0) + 2: int(col1) - 2]
    is_lime = np.linalg.norm(band - LIME, axis=-1) < 0.15
    assert is_lime.any(axis=0).mean() > 0.95
    # and no lime far from it (the legend box is outside the map's columns)
    away = img[int(round(row)) + 15:, int(col0) + 2: int(col1) - 2]
    assert (np.linalg.norm(away - LIME, axis=-1) < 0.15).sum() == 0


def test_render_map_crop_and_clim(tmp_path):
    x, y, theta = slab()
    png = tmp_path / "crop.png"
    lay = render.render_map(png, x, y, theta, extent_um=(20.0, 100.0, 10.0, 50.0), clim=(-3, 3), pixel_um=1.0)
    assert lay.um_per_px == pytest.approx(80.0 / render.MAP_LONG_SIDE_PX)
    assert_not_blank(picture(png))
    with pytest.raises(ValueError, match="clim"):
        render.render_map(png, x, y, theta, clim=(3, -3))


def make_run(run_dir, n_frames: int = 3, dim: int = 2):
    """A run folder: frames (+ pvd) and a fronts.csv with a missing plastic front at t = 0."""
    for k in range(n_frames):
        t = 0.5 * k
        if dim == 2:
            x, y, theta = slab(t=t)
            X = np.column_stack([x, y])
        else:
            X = np.linspace(0, 50, 200)[:, None]
            theta = np.sin(X[:, 0] + t)
        n = len(X)
        fields = {"x": X, "U": np.zeros_like(X), "rho": 3.5 + 0.01 * theta, "e": np.zeros(n), "P": 10 * theta,
                  "mat": np.zeros(n, int), "drive": np.where(X[:, -1] < 1.0, 0, -1), "theta_dot": theta}
        io.write_frame(run_dir, k, t, fields)
    (run_dir / "fronts.csv").write_text("t_ns,y_elastic_um,y_plastic_um\n0,5.0,\n0.5,15.0,8.0\n1.0,25.0,12.0\n")


def test_render_run_writes_one_png_per_frame(tmp_path):
    make_run(tmp_path)
    t0 = time.perf_counter()
    pngs = render.render_run(tmp_path)
    print(f"\nrender_run: {len(pngs)} frames in {time.perf_counter() - t0:.2f} s")
    assert [p.name for p in pngs] == [f"theta_dot_per_ns_{k:04d}.png" for k in range(3)]
    for p in pngs:
        assert_not_blank(picture(p))
    # the frame at t = 1 ns has its elastic front (y = 25 um) drawn
    lay = render.map_layout((0.0 + 0.5, 160.0 - 0.5, 1.5, 60.0 - 0.5))  # bounds of the material particles
    _, row = lay.pixel(0.0, 25.0)
    band = picture(pngs[2])[int(round(row)) - 2: int(round(row)) + 3]
    assert (np.linalg.norm(band - LIME, axis=-1) < 0.15).any(axis=0).sum() > 0.5 * lay.width_px


def test_render_command_options_and_errors(tmp_path, capsys):
    make_run(tmp_path, n_frames=2)
    assert render_command.main([str(tmp_path), "--field", "rho_gcc", "--clim", "3.4", "3.6", "--crop", "0", "80", "0", "40",
                        "--pixel-um", "1"]) == 0
    assert "wrote 2 renders" in capsys.readouterr().out
    assert sorted(p.name for p in (tmp_path / "renders").iterdir()) == ["rho_gcc_0000.png", "rho_gcc_0001.png"]
    with pytest.raises(ValueError, match=r"field='nope'.*theta_dot_per_ns"):
        render.render_run(tmp_path, field="nope")
    with pytest.raises(ValueError, match="velocity_kms.*3 components"):
        render.render_run(tmp_path, field="velocity_kms")
    with pytest.raises(ValueError, match="crop"):
        render.render_run(tmp_path, crop=(50, 10, 0, 40))
    with pytest.raises(SystemExit):
        render_command.main([str(tmp_path), "--crop", "50", "10", "0", "40"])
    with pytest.raises(ValueError, match="no frames"):
        render.render_run(tmp_path / "empty")


def test_render_run_refuses_1d_runs(tmp_path):
    make_run(tmp_path, n_frames=1, dim=1)
    with pytest.raises(ValueError, match="1D frame"):
        render.render_run(tmp_path)


def test_read_fronts_and_matching_time(tmp_path):
    make_run(tmp_path, n_frames=1)
    fronts = io.read_fronts(tmp_path / "fronts.csv")
    assert np.isnan(fronts["y_plastic_um"][0]) and fronts["y_elastic_um"][2] == 25.0
    assert render.fronts_at(fronts, 0.5) == {"elastic": 15.0, "plastic": 8.0}
    assert render.fronts_at(fronts, 0.7) == {}
    (tmp_path / "bad.csv").write_text("t_ns,y_um\n0,1\n")
    with pytest.raises(ValueError, match="y_elastic_um"):
        io.read_fronts(tmp_path / "bad.csv")


def profile(t: float) -> Profile:
    y = np.linspace(0, 50, 300)
    step = 1.0 / (1.0 + np.exp((y - 10.0 * t - 5.0) / 0.5))
    return Profile(y_um=y, u_kms=2 * step, rho_gcc=3.5 + 0.5 * step, P_GPa=100 * step, e_MJkg=2 * step,
                   sigma_yy_GPa=-110 * step)


def test_matplotlib_plots_write_pictures(tmp_path):
    times = [0.5, 1.0, 2.0, 3.0]
    profs = [(t, profile(t)) for t in times]
    render.plot_profiles(tmp_path / "profiles.png", profs)
    render.plot_xt(tmp_path / "xt.png", times, [p.y_um for _, p in profs], [p.P_GPa for _, p in profs], "P (GPa)")
    render.plot_fronts(tmp_path / "fronts.png", times, [10, 20, 40, 60], [None, 8, 15, 22],
                       experiment={"t_ns": [1.0, 2.0], "y_elastic_um": [19.0, 41.0]})
    for name in ("profiles.png", "xt.png", "fronts.png"):
        assert_not_blank(picture(tmp_path / name))
    with pytest.raises(ValueError, match="repeated times"):
        render.plot_xt(tmp_path / "bad.png", [1.0, 1.0], [profs[0][1].y_um] * 2, [profs[0][1].P_GPa] * 2, "P")
    with pytest.raises(ValueError, match="experiment keys"):
        render.plot_fronts(tmp_path / "bad.png", times, times, times, experiment={"t": [1.0]})
    assert not (tmp_path / "bad.png").exists()
