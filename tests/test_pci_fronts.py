"""The front rule of the synthetic and measured phase-contrast images (tishock.pci.find_fronts)
on fronts of known position: sharp and slightly smeared phase steps of 3, 10 and 30 rad, whose
Fresnel fringes gave the displacement rule spurious fronts 5-6 um from the edge; the edge model
against the propagation; the ray-crossing number; and the frames' mass field, which the
gridding uses (docs/pci.md)."""

import math
from pathlib import Path

import numpy as np
import pytest

from conftest import use_runtime
from tishock import io, pci

E, Z = 7.0, 110.0
SQRT_LZ = math.sqrt(pci.wavelength_nm(E) * 1e-3 * Z * 1e3)
EDGE_UM = 30.325  # midway between two samples
DY_UM = 0.05


def _front_lineout(dphi: float, width_um: float) -> tuple[np.ndarray, np.ndarray]:
    """(y, relative intensity) over 0-60 um behind a front at EDGE_UM: the phase rises by dphi
    toward +y (density falling, as at a shock front) over an erf of 1/e half-width width_um (0: a
    step), the amplitude with it as carbon's beta/delta gives (exp(+(beta/delta) phi)), propagated
    110 mm on a grid padded by pad_px and the detector's blur. Returns the unpadded window."""
    delta, beta = pci.optical_constants("C", E)
    pad = pci.pad_px(E, Z, DY_UM)
    y = DY_UM * np.arange(-pad, int(round(60.0 / DY_UM)) + 1 + pad)
    s = (y > EDGE_UM).astype(float) if width_um == 0 else 0.5 * (1.0 + np.vectorize(math.erf)((y - EDGE_UM) / width_um))
    phi = pci.periodic_join((dphi * s)[:, None], pad // 2, 0)
    u = np.exp(phi * (1j + beta / delta))
    I = pci.gaussian_blur(np.abs(pci.propagate(u, 1.0, DY_UM, E, Z)) ** 2, 1.0, DY_UM, pci.DETECTOR_FWHM_UM)[:, 0]
    ahead = np.exp(2.0 * beta / delta * dphi)  # the flat field: the sample ahead of the front
    return y[pad:len(y) - pad], I[pad:len(y) - pad] / ahead


def test_the_edge_model_is_the_propagated_step():
    """A phase step through the Fresnel integrals, |1 + (exp(i dphi) - 1) G|^2, against the
    angular-spectrum propagation of the same step; G(0) = 1/2 at the edge."""
    assert pci.fresnel_edge_field(np.array([0.0]), SQRT_LZ ** 2)[0] == pytest.approx(0.5)
    dphi = 2.0
    pad = pci.pad_px(E, Z, DY_UM)
    y = DY_UM * np.arange(-pad, int(round(60.0 / DY_UM)) + 1 + pad)
    phi = pci.periodic_join((dphi * (y > EDGE_UM))[:, None], pad // 2, 0)
    I = np.abs(pci.propagate(np.exp(1j * phi), 1.0, DY_UM, E, Z)[:, 0]) ** 2
    near = np.abs(y - EDGE_UM) < 15.0
    G = pci.fresnel_edge_field(y[near] - EDGE_UM, SQRT_LZ ** 2)
    model = np.abs(1.0 + (np.exp(1j * dphi) - 1.0) * G) ** 2
    assert np.max(np.abs(I[near] - model)) < 0.02


@pytest.mark.parametrize("width_um", [0.0, 0.05])
@pytest.mark.parametrize("dphi", [3.0, 10.0, 30.0])
def test_a_sharp_front_is_found_at_its_edge(dphi, width_um):
    """A front of 3-30 rad, sharp or 50 nm wide (the measured fronts' width): the displacement
    rule alone (the rule before) puts fronts 4-7 um from the edge; find_fronts finds one front,
    by its Fresnel pattern, within two grid steps (0.1 um) of the edge, with the phase step mod
    2 pi and the transmission ratio exp(2 (beta/delta) dphi) the step was made with."""
    y, I = _front_lineout(dphi, width_um)
    E_um = pci.displacement_um(y, I, 4.0 * SQRT_LZ)
    before = np.array([y[i] - E_um[i] for i in pci._peaks(E_um, pci.MIN_PROMINENCE_UM)])
    assert np.max(np.abs(before - EDGE_UM)) > 2.0, before
    fronts = pci.find_fronts(y, I, SQRT_LZ)
    assert [f["rule"] for f in fronts] == ["edge"], fronts
    assert fronts[0]["y_um"] == pytest.approx(EDGE_UM, abs=2 * DY_UM)
    wrapped = (fronts[0]["phase_step_mod_2pi_rad"] - dphi + math.pi) % (2 * math.pi) - math.pi
    assert abs(wrapped) < 0.05
    delta, beta = pci.optical_constants("C", E)
    assert fronts[0]["transmission_ratio"] == pytest.approx(math.exp(2 * beta / delta * dphi), abs=0.01)


def test_a_wide_weak_front_keeps_the_displacement_rule():
    """A front 3 um wide of 3 rad (geometric optics: rays do not cross) is no sharp front; the
    displacement rule places it at its steepest point, within 0.5 um."""
    y, I = _front_lineout(3.0, 3.0)
    assert pci.find_sharp_fronts(y, I, SQRT_LZ) == []
    fronts = pci.find_fronts(y, I, SQRT_LZ)
    assert [f["rule"] for f in fronts] == ["displacement"]
    assert fronts[0]["y_um"] == pytest.approx(EDGE_UM, abs=0.5)


def _displacement_sources(y, I) -> list[float]:
    """The displacement rule alone: the source y0 = Y - E(Y) of every displacement peak."""
    E_um = pci.displacement_um(y, I, 4.0 * SQRT_LZ)
    return [float(y[i] - E_um[i]) for i in pci._peaks(E_um, pci.MIN_PROMINENCE_UM)]


@pytest.mark.parametrize("dphi, width_um", [(25.0, 0.8), (40.0, 0.4), (12.0, 2.5)])
def test_the_ramp_rule_finds_fronts_where_rays_cross(dphi, width_um):
    """Fronts 0.4-2.5 um wide of 12-40 rad (between the values of the ramp rule's table): rays
    cross, the displacement peaks' sources lie 1.3-10 um off; rule "ramp" finds one front, by its
    forward model, within 0.05 um of the middle of the phase step."""
    y, I = _front_lineout(dphi, width_um)
    before = _displacement_sources(y, I)
    assert max(abs(v - EDGE_UM) for v in before) > 1.0, before
    fronts = pci.find_fronts(y, I, SQRT_LZ, rule="ramp")
    assert [f["rule"] for f in fronts] == ["ramp"], fronts
    assert fronts[0]["y_um"] == pytest.approx(EDGE_UM, abs=0.05)


@pytest.mark.parametrize("dphi, width_um", [(25.0, 0.8), (40.0, 0.4), (20.0, 0.2), (12.0, 2.5)])
def test_the_fringe_rule_places_a_diffracting_front_at_its_edge(dphi, width_um):
    """Fronts 0.2-2.5 um wide of 12-40 rad: too wide for the edge fit, the light they bend
    makes caustics whose displacement peaks lie 1-10 um off, and the fringes they throw ahead
    follow one edge's chirp (y_n - y_e)^2 = 2 lambda z (n + n0) from order 0.9-2.1 on. The
    default rule gives one front, by its fringes, within 0.4 um of the middle of the phase step
    (measured +0.02 to +0.08 um at 0.2-0.8 um wide, +0.31 at 2.5)."""
    y, I = _front_lineout(dphi, width_um)
    assert max(abs(v - EDGE_UM) for v in _displacement_sources(y, I)) > 1.0
    fronts = pci.find_fronts(y, I, SQRT_LZ)
    assert [f["rule"] for f in fronts] == ["fringes"], fronts
    assert fronts[0]["y_um"] == pytest.approx(EDGE_UM, abs=0.4)
    assert fronts[0]["order0"] < pci.MAX_FIRST_ORDER and fronts[0]["fringes"] >= pci.MIN_FRINGES


def test_the_chirp_law_gives_back_its_edge_and_order():
    """fit_chirp on maxima placed exactly on (y_n - y_e)^2 = 2 lambda z (n + n0) returns y_e and
    n0 with no misfit (to 1e-6 um: a least-squares solve); fringe_chirps finds that run in a lineout that peaks there (and only
    there), and a periodic ripple of the same mean spacing is no chirp."""
    lz = SQRT_LZ ** 2
    y_max = 40.0 + np.sqrt(2 * lz * (np.arange(8) + 0.37))
    y_e, n0, misfit = pci.fit_chirp(y_max, lz)
    assert y_e == pytest.approx(40.0, abs=1e-6) and n0 == pytest.approx(0.37, abs=1e-6) and misfit < 1e-6
    y = np.arange(0.0, 80.0, DY_UM)
    bumps = sum(np.exp(-0.5 * ((y - m) / 0.15) ** 2) for m in y_max)
    (run,) = pci.fringe_chirps(y, 1.0 + bumps, lz)
    assert run["fringes"] == 8 and run["edge_um"] == pytest.approx(40.0, abs=0.05)
    ripple = 1.0 + 0.1 * np.cos(2 * np.pi * (y - y_max[0]) / np.mean(np.diff(y_max)))
    assert pci.fringe_chirps(y, ripple, lz) == []


def test_the_ramp_rule_finds_an_sph_columns_two_fronts_within_one_D():
    """The 1D diamond column at D = 0.25 um (6e12 W/cm^2) at 8 ns, its density laid in a strip of
    columns and imaged through 300 um along the beam (plane; the fronts' steps ~10 rad over
    ~2 um: rays cross): rule "ramp" finds the elastic and the plastic front within one D of the
    particle data's (u at half its jump). The pattern rule finds the elastic front by its
    fringes, within one D too (measured -0.02 um), and the plastic one, whose fringes fall on the
    elastic front's, by its displacement peak > 2 um off (measured +2.3 um)."""
    from tishock import diagnostics as dg, exact
    from tishock.run import hel_velocity_kms
    from tishock.scenarios import diamond

    use_runtime("f64")
    D = 0.25
    sim = diamond.setup(dim=1, D_um=D, intensity_W_cm2=6e12)
    sim.run(8.0)
    f = sim.fields()
    mat = sim.materials[0]
    el, pl = dg.wave_structure(dg.axis_profile(f), hel_velocity_kms(mat), D,
                               rho_hel_gcc=float(exact.yielding_hel_state(mat).rho_gcc))
    xs = D * (np.arange(12) + 0.5)
    col = f["x"][:, 0]
    piston = f["drive"] >= 0
    sample = pci.Sample(np.repeat(xs, len(col)), np.tile(col, len(xs)), np.tile(f["rho"], len(xs)),
                        np.tile(f["mass"] * D, len(xs)), D, mat.rho0, 1.2, float(xs.mean()), float(col[piston].max()))
    optics = pci.Optics(geometry="plane", thickness_um=300.0, dx_um=D)
    image = pci.synthetic_image(sample, (xs.mean() - 0.5 * D, xs.mean() + 0.5 * D, pl.y_um - 25.0, el.y_um + 15.0), optics)
    I = image.relative.mean(axis=1)
    delta, beta = pci.optical_constants("C", E)
    pattern = pci.find_fronts(image.y_um, I, SQRT_LZ)[:2]
    ramp = pci.find_fronts(image.y_um, I, SQRT_LZ, rule="ramp", beta_over_delta=beta / delta)
    assert [g["rule"] for g in pattern] == ["fringes", "displacement"]
    assert abs(pattern[0]["y_um"] - el.y_um) < D and abs(pattern[1]["y_um"] - pl.y_um) > 2.0
    assert [g["rule"] for g in ramp] == ["ramp", "ramp"]
    assert ramp[0]["y_um"] == pytest.approx(el.y_um, abs=D) and ramp[1]["y_um"] == pytest.approx(pl.y_um, abs=D)


def test_a_front_rule_that_does_not_exist_is_refused():
    y, I = _front_lineout(3.0, 1.0)
    with pytest.raises(ValueError, match="rule='fit' is not allowed; choose one of pattern, ramp"):
        pci.find_fronts(y, I, SQRT_LZ, rule="fit")


def test_the_ray_crossing_number_of_a_parabolic_phase():
    """phi = -c y^2 / 2 focuses every ray: N = (lambda z / 2 pi) c."""
    y = np.linspace(-10.0, 10.0, 401)
    c = 0.7
    assert pci.ray_crossing_number(y, -0.5 * c * y ** 2, SQRT_LZ ** 2) == pytest.approx(SQRT_LZ ** 2 * c / (2 * math.pi), rel=1e-9)


def _step_frame(tmp_path, with_mass: bool):
    """A frame of a lattice of spacing 0.5 um holding rho = 3.5 below y = 0 and 4.5 above, each
    particle of mass rho D^2 (D = 0.5), written by io.write_frame and read back."""
    D = 0.5
    gx, gy = np.meshgrid(D * (np.arange(40) + 0.5), D * (np.arange(-20, 20) + 0.5))
    x = np.column_stack([gx.ravel(), gy.ravel()])
    n = len(x)
    rho = np.where(x[:, 1] > 0, 4.5, 3.5)
    fields = {"x": x, "U": np.zeros_like(x), "rho": rho, "e": np.zeros(n), "P": np.zeros(n),
              "mat": np.zeros(n, int), "drive": np.full(n, -1), "theta_dot": np.zeros(n)}
    if with_mass:
        fields["mass"] = rho * D ** 2
    return io.read_frame(io.write_frame(tmp_path, 0, 0.0, fields)), fields


def test_frames_hold_the_mass_and_the_gridding_uses_it(tmp_path):
    """The frame's mass (g/cm^3 um^2) sets each particle's volume m / rho and kernel h = 1.2
    sqrt(m / rho) = 0.6 um: 1.5 um from the density step (past the support 2 h = 1.2 um) the
    field is the side's value. A frame without the field takes rho0 D0^2 for every particle: with
    the scene's D0 given as 2 um (h = 2.4 um), the same point feels the step."""
    (points, data), fields = _step_frame(tmp_path / "new", with_mass=True)
    assert np.allclose(data["mass"], fields["mass"], rtol=0, atol=0)
    sample = pci.sample_from_frame(points, data, 2.0, 3.5, 1.2, 10.0, False)
    assert np.array_equal(sample.mass_gcc_um2, fields["mass"])
    at = dict(x_grid_um=np.array([9.0, 10.0, 11.0]), y_grid_um=np.array([-1.5, 0.0, 1.5]))
    rho = pci.grid_density(sample.x_um, sample.y_um, sample.rho_g_cc, sample.mass_gcc_um2, 1.2, **at)
    assert rho[0, 1] == pytest.approx(3.5, rel=1e-12) and rho[2, 1] == pytest.approx(4.5, rel=1e-12)

    (points, data), _ = _step_frame(tmp_path / "old", with_mass=False)
    assert "mass" not in data
    old = pci.sample_from_frame(points, data, 2.0, 3.5, 1.2, 10.0, False)
    assert np.all(old.mass_gcc_um2 == 3.5 * 2.0 ** 2)
    rho = pci.grid_density(old.x_um, old.y_um, old.rho_g_cc, old.mass_gcc_um2, 1.2, **at)
    assert rho[0, 1] > 3.5 * 1.01 and rho[2, 1] < 4.5 * 0.99


def test_a_frame_with_a_bad_mass_is_refused(tmp_path):
    (points, data), _ = _step_frame(tmp_path, with_mass=True)
    data["mass"][3] = 0.0
    with pytest.raises(ValueError, match="mass field has 1 values that are not > 0"):
        pci.sample_from_frame(points, data, 0.5, 3.5, 1.2, 10.0, False)


PAPER_LINEOUTS = Path(__file__).parent / "data" / "pci_paper_lineouts.npz"
TOO_CLOSE = pytest.mark.xfail(strict=True, raises=AssertionError,
                              reason="5 ns: the elastic and plastic fronts 4.3-4.7 um apart, inside one fringe "
                                     "(sqrt(2 lambda z) = 6.2 um) of each other; their chirps overlap and the "
                                     "displacement rule's peaks are caustics (docs/pci.md)")


@pytest.mark.parametrize("key", [
    pytest.param("rz7e12_5ns", marks=TOO_CLOSE), "rz7e12_8ns", "rz7e12_10ns", "rz7e12_12ns",
    pytest.param("planar5.9e12_5ns", marks=TOO_CLOSE), "planar5.9e12_8ns", "planar5.9e12_10ns", "planar5.9e12_12ns",
])
def test_the_labels_follow_the_fronts_at_the_papers_resolution(key):
    """Lineouts of `tishock pci` (axisymmetric, 7 keV, 110 mm) on the paper-resolution runs
    (D = 0.25 um; the round spot at 7e12 W/cm^2 and the planar slab at 5.9e12), kept in
    tests/data with the particle data's fronts (docs/pci.md says how they were made): the
    first front the rule lists is the elastic one and the second the plastic one, each within
    4 D = 1 um of the particle data's (measured: the elastic front by its fringes -0.33 um at
    every time, the plastic by its displacement peak -0.86 / -0.80 um at 8 ns, +0.56 / +0.64 at
    10). Before the fringe rule the round spot's first two were the elastic front's fringes,
    9.5 and 17.6 um ahead at 8 ns, 9.5 and 23.8 at 10."""
    with np.load(PAPER_LINEOUTS) as data:
        I = data[f"{key}_I"].astype(np.float64)
        y0, dy, sqrt_lz, elastic, plastic, _ = data[f"{key}_meta"]
    y = y0 + dy * np.arange(len(I))
    fronts = pci.find_fronts(y, I, sqrt_lz)
    assert abs(fronts[0]["y_um"] - elastic) < 1.0, (fronts[:3], elastic, plastic)
    if math.isfinite(plastic):  # the plastic front has vanished by 12 ns
        assert abs(fronts[1]["y_um"] - plastic) < 1.0, (fronts[:3], elastic, plastic)
