"""Synthetic X-ray phase-contrast images (tishock.pci, tishock pci) against independent answers:
the propagation's invariants and the Fresnel edge (PHYSICS.md section 9), the paper's
transmission, and the fronts of a tishock 2D run found in its image against its particle data."""

import math

import numpy as np
import pytest

from conftest import use_runtime
from tishock import io, pci
from tishock.commands import cli
from tishock.commands import pci as pci_command
from tishock.run import run_scene
from tishock.scenarios import diamond

E, Z = 7.0, 110.0
SQRT_LZ = math.sqrt(pci.wavelength_nm(E) * 1e-3 * Z * 1e3)


def _step_intensity(dphi: float, dy: float = 0.02, n: int = 2 ** 15) -> tuple[np.ndarray, np.ndarray]:
    """(y from the edge, intensity) behind a phase step of dphi over half of a periodic grid (the
    other edge n dy / 2 away), edge halfway between two samples."""
    y = (np.arange(n) - n // 2 + 0.5) * dy
    u = np.where((y > 0) & (y < 0.5 * n * dy - dy), np.exp(1j * dphi), 1.0 + 0j)
    return y, np.abs(pci.propagate(u[:, None], 1.0, dy, E, Z)[:, 0]) ** 2


def test_optical_constants_and_transmission_of_diamond():
    """Henke: carbon at 7 keV delta/rho = 4.250e-6, beta/rho = 9.21e-9 cm^3/g, mu/rho = 6.54 cm^2/g;
    1.5 mm of diamond at rest transmits the paper's 3.1 +- 0.2 %."""
    delta, beta = pci.optical_constants("C", E)
    assert delta == pytest.approx(4.250e-6, rel=2e-3)
    assert beta == pytest.approx(9.21e-9, rel=5e-3)
    assert pci.mu_per_rho_cm2_g(beta, E) == pytest.approx(6.54, abs=0.01)
    T = float(np.abs(pci.transmission(pci.project_plane(3.51, 1500.0), delta, beta, E)) ** 2)
    assert T == pytest.approx(0.031, abs=0.002)
    assert pci.wavelength_nm(E) == pytest.approx(0.17712, abs=1e-5) and SQRT_LZ == pytest.approx(4.41, abs=0.01)


def test_propagation_keeps_the_mean_intensity():
    rng = np.random.default_rng(1)
    u = np.exp(1j * 30.0 * rng.random((256, 128)))  # a strong random phase object, no absorption
    I = np.abs(pci.propagate(u, 0.25, 0.05, E, Z)) ** 2
    assert abs(I.mean() - 1.0) < 1e-6


@pytest.mark.parametrize("dphi", [0.5, math.pi / 2, 2.0, 3.0])
def test_sharp_phase_step_at_the_edge_is_cos2_half_dphi(dphi):
    """At the geometric edge the field is the mean of the two sides: I = cos^2(dphi / 2)."""
    y, I = _step_intensity(dphi)
    edge = 0.5 * (I[len(y) // 2 - 1] + I[len(y) // 2])  # the samples at -dy/2 and +dy/2
    assert edge == pytest.approx(math.cos(dphi / 2) ** 2, abs=0.02)


def test_weak_step_fringes_lie_half_a_fresnel_length_from_the_edge():
    y, I = _step_intensity(0.05)
    near = np.abs(y) < 2.0 * SQRT_LZ
    lo, hi = y[near][np.argmin(I[near])], y[near][np.argmax(I[near])]
    assert sorted([lo, hi]) == pytest.approx([-0.5 * SQRT_LZ, 0.5 * SQRT_LZ], abs=0.1 * SQRT_LZ)
    assert lo * hi < 0  # one on each side


def test_the_abel_matrix_projects_a_uniform_disc_to_its_chords():
    r = np.arange(0, 100, 0.5)
    x = np.array([0.0, 30.0, 99.0])
    chords = pci.abel_matrix(r, 0.5, x).sum(axis=1)
    assert chords == pytest.approx(2.0 * np.sqrt(99.75 ** 2 - x ** 2), rel=1e-9)


@pytest.fixture(scope="module")
def run_8ns(tmp_path_factory):
    """A 2D slab at D = 1 um to 8 ns, 300 um wide (the spot axis 150 um from the symmetry plane),
    frames at 5 and 8 ns."""
    use_runtime("f64")
    out = tmp_path_factory.mktemp("pci") / "run"
    sim = diamond.setup(dim=2, D_um=1.0, t_end_ns=8.0, width_um=300.0, output_times_ns=(5.0, 8.0))
    run_scene(sim, out, render=False, log=lambda *a: None)
    return out


def _image_fronts(run, t_ns, window):
    frames = dict(io.read_pvd(run))
    points, data = io.read_frame(frames[t_ns])
    sample = pci.sample_from_frame(points, data, 1.0, 3.51, 1.2, 150.0, True)
    image = pci.synthetic_image(sample, window, pci.Optics())
    I = pci.lineout(image.relative, image.x_um, 150.0, 10.0)
    fr = io.read_fronts(run / "fronts.csv")
    k = int(np.argmin(np.abs(fr["t_ns"] - t_ns)))
    found = [f["y_um"] for f in pci.find_fronts(image.y_um, I, SQRT_LZ)[:2]]
    return np.array(found), np.array([fr["y_elastic_um"][k], fr["y_plastic_um"][k]]), image


@pytest.fixture(scope="module")
def fronts_8ns(run_8ns):
    """_image_fronts of the 8 ns frame over the spot axis +-10 um, y 60-170 um (made once)."""
    return _image_fronts(run_8ns, 8.0, (140.0, 160.0, 60.0, 170.0))


def test_run_fronts_in_the_image_within_one_D_after_the_measured_offset(run_8ns, fronts_8ns):
    """The rule's offset (image front - particle front) is measured at 5 ns and applied at 8 ns:
    elastic and plastic fronts then lie within D = 1 um of the particle data's."""
    img5, par5, _ = _image_fronts(run_8ns, 5.0, (140.0, 160.0, 30.0, 100.0))
    img8, par8, image = fronts_8ns
    offset = img5 - par5
    assert np.all(np.abs(offset) < 3.0)  # the rule's own offset: a front's steepest point vs u/2
    assert np.all(np.abs(img8 - offset - par8) < 1.0), (img8, offset, par8)
    assert image.transmission_at_rest == pytest.approx(0.031, abs=0.002)


def test_a_detector_png_reads_back_to_the_same_fronts(fronts_8ns, tmp_path):
    _, _, image = fronts_8ns
    square = pci.square_pixels(image.relative, 0.25, 0.05)
    y_sq = image.y_um[0] - 0.5 * 0.05 + 0.25 * (np.arange(square.shape[0]) + 0.5)
    pci.write_detector_png(tmp_path / "d.png", square, 0.25)
    counts, pixel = pci.read_detector_image(tmp_path / "d.png")
    assert pixel == pytest.approx(0.25, rel=1e-6) and counts.shape == square.shape
    x = image.x_um[0] + pixel * np.arange(counts.shape[1])
    want = [f["y_um"] for f in pci.find_fronts(y_sq, pci.lineout(square, x, 150.0, 10.0), SQRT_LZ)]
    got = [f["y_um"] for f in pci.find_fronts(y_sq, pci.lineout(counts, x, 150.0, 10.0), SQRT_LZ)]
    assert got[:2] == pytest.approx(want[:2], abs=0.05)


def test_the_command_writes_images_lineouts_and_fronts(run_8ns):
    assert cli.main(["pci", str(run_8ns), "--t-ns", "8", "--window", "140", "160", "60", "170"]) == 0
    report = io.read_json(run_8ns / "pci" / "fronts.json")
    entry = report["times"][0]
    assert entry["elastic"]["offset_um"] == pytest.approx(entry["elastic"]["y_image_um"] - entry["elastic"]["y_particles_um"])
    assert abs(entry["elastic"]["offset_um"]) < 3.0 and abs(entry["plastic"]["offset_um"]) < 3.0
    for name in ("pci_8ns.png", "lineout_8ns.csv", "lineouts.png", "beside_8ns.png"):
        assert (run_8ns / "pci" / name).is_file()
    assert entry["ray_crossing_number"] < 1.0  # axisymmetric at 8 ns: rays do not cross
    assert all(f["rule"] == "displacement" for f in entry["fronts_image"])  # fronts ~6-10 um wide: no sharp one


def test_the_strain_rate_beside_the_image_is_the_same_frame_and_window(run_8ns):
    """The strain-rate map the command sets beside the image: the half slab mirrored, so the
    window across the spot axis (x = 150 um) is filled on both sides, and its strongest
    compression along the axis band lies at one of the particle data's fronts."""
    frame = dict(io.read_pvd(run_8ns))[8.0]
    window = (140.0, 160.0, 60.0, 170.0)
    m = pci_command.strain_rate_window(frame, window, io.mirror_plane_x_um(run_8ns), 1.0)
    assert io.mirror_plane_x_um(run_8ns) == pytest.approx(150.0)
    assert m.shape == (110, 20) and np.isfinite(m).all()
    assert m[:, :10] == pytest.approx(m[:, :9:-1])  # the mirror image
    y = 60.5 + np.arange(110)
    fr = io.read_fronts(run_8ns / "fronts.csv")
    k = int(np.argmin(np.abs(fr["t_ns"] - 8.0)))
    strongest = y[np.argmin(m.mean(axis=1))]
    assert min(abs(strongest - fr["y_elastic_um"][k]), abs(strongest - fr["y_plastic_um"][k])) < 3.0


def test_the_plane_geometry_warns_that_rays_cross(run_8ns, capsys):
    """The plane geometry at 8 ns (Delta phi ~ 50 rad over a 6-10 um front): rays cross
    (ray-crossing number > 1), the command says so and records it."""
    assert cli.main(["pci", str(run_8ns), "--t-ns", "8", "--geometry", "plane", "--window", "140", "160", "60",
                     "170"]) == 0
    assert "rays cross" in capsys.readouterr().err
    assert io.read_json(run_8ns / "pci" / "fronts.json")["times"][0]["ray_crossing_number"] > 1.0


def test_the_default_window_starts_past_the_moved_piston(run_8ns):
    """The command as the README gives it (no --window): the window starts past the piston
    layer, which has moved into the sample under the spot, so no grid point lies in the empty
    ground behind it (before, that ground was NaN and made the whole image NaN); the image is
    finite and the elastic front is found within 3 um of the particle data's."""
    assert cli.main(["pci", str(run_8ns), "--t-ns", "8"]) == 0
    entry = io.read_json(run_8ns / "pci" / "fronts.json")["times"][0]
    points, data = io.read_frame(dict(io.read_pvd(run_8ns))[8.0])
    top = points[:, 1][data["piston"] != 0].max()
    assert entry["window_um"][2] > top
    counts, _ = pci.read_detector_image(run_8ns / "pci" / "pci_8ns.png")
    assert counts.std() > 0
    assert entry["elastic"]["y_image_um"] is not None
    assert abs(entry["elastic"]["offset_um"]) < 3.0


@pytest.mark.parametrize("argv, words", [
    (["--t-ns", "7"], ["--t-ns=7", "5, 8"]),
    (["--distance-mm", "-110"], ["--distance-mm", "-110", "> 0"]),
    (["--window", "140", "160", "100", "105"], ["--window=140 160 100 105", "17.7 um"]),
    (["--energy-keV", "40"], ["--energy-keV=40", "30 keV"]),
])
def test_bad_input_exits_2_before_any_work(run_8ns, argv, words, capsys):
    sentinel = run_8ns / "pci" / "fronts.json"
    sentinel.parent.mkdir(exist_ok=True)
    before = sentinel.read_bytes() if sentinel.exists() else None
    assert _exit_code(["pci", str(run_8ns), *argv]) == 2
    err = capsys.readouterr().err
    assert all(w in err for w in words), err
    assert (sentinel.read_bytes() if sentinel.exists() else None) == before


def _exit_code(argv) -> int:
    """The command's exit code, argparse's refusals (SystemExit) included."""
    try:
        return cli.main(argv)
    except SystemExit as stop:
        return stop.code


def test_a_missing_run_folder_exits_2(tmp_path, capsys):
    assert _exit_code(["pci", str(tmp_path / "nowhere")]) == 2
    assert "argument run_dir" in capsys.readouterr().err


def test_flat_field_correction():
    image = np.array([[110.0, 210.0], [60.0, 100.0]])
    flat = np.array([[210.0, 410.0], [110.0, 210.0]])
    dark = np.full((2, 2), 10.0)
    assert np.allclose(pci.flat_field_corrected(image, flat, dark), [[0.5, 0.5], [0.5, 0.45]])
    assert np.allclose(pci.flat_field_corrected(image, flat), image / flat)
    with pytest.raises(ValueError, match="flat is 3 x 2 pixels, the image 2 x 2"):
        pci.flat_field_corrected(image, np.ones((2, 3)))
    with pytest.raises(ValueError, match="flat: 1 pixels are not brighter than the dark"):
        pci.flat_field_corrected(image, np.where(flat > 400, 10.0, flat), dark)


def test_a_measured_image_gives_the_fronts_of_its_relative_image(fronts_8ns, tmp_path):
    """A shot as a detector records it: the synthetic image times a flat field (the beam's
    Gaussian, 16-bit counts) plus a dark frame, in three PNGs; ``tishock pci-image`` corrects it
    and finds the fronts the relative image gives, by the same rule."""
    _, _, image = fronts_8ns
    relative = pci.square_pixels(image.relative, 0.25, 0.05)
    y = image.y_um[0] - 0.5 * 0.05 + 0.25 * (np.arange(relative.shape[0]) + 0.5)
    x = image.x_um[0] + 0.25 * np.arange(relative.shape[1])
    beam = 30000.0 * np.exp(-((x[None, :] - 150.0) ** 2 + (y[:, None] - 100.0) ** 2) / (2 * 200.0 ** 2))
    dark = np.full_like(relative, 800.0)
    for name, counts in (("shot", relative * beam + dark), ("flat", beam + dark), ("dark", dark)):
        pci.write_detector_png(tmp_path / f"{name}.png", counts / pci.COUNTS_PER_UNIT, 0.25)
    want = [f["y_um"] for f in pci.find_fronts(y, pci.lineout(relative, x, 150.0, 10.0), SQRT_LZ)][:2]
    out = tmp_path / "out"
    assert cli.main(["pci-image", str(tmp_path / "shot.png"), "--flat", str(tmp_path / "flat.png"), "--dark",
                     str(tmp_path / "dark.png"), "--axis-x-um", str(150.0 - x[0]), "--y0-um", str(y[0]),
                     "--out", str(out)]) == 0
    got = [f["y_um"] for f in io.read_json(out / "fronts.json")["fronts"]][:2]
    assert len(want) == 2 and got == pytest.approx(want, abs=0.05)
    assert (out / "lineout.csv").is_file() and (out / "lineout.png").is_file()


def test_pci_image_refuses_bad_input_before_writing(tmp_path, capsys):
    pci.write_detector_png(tmp_path / "a.png", np.ones((40, 30)), 0.25)
    pci.write_detector_png(tmp_path / "b.png", np.ones((40, 20)), 0.25)
    cases = [(["--dark", str(tmp_path / "a.png")], "--dark needs --flat"),
             ([], "give --flat FLAT"),
             (["--flat", str(tmp_path / "missing.png")], "--flat='"),
             (["--flat", str(tmp_path / "b.png")], "--flat is 20 x 40 pixels, the IMAGE 30 x 40"),
             (["--flat", str(tmp_path / "a.png"), "--energy-keV", "90"], "--energy-keV=90")]
    for extra, message in cases:
        assert cli.main(["pci-image", str(tmp_path / "a.png"), "--out", str(tmp_path / "out"), *extra]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
