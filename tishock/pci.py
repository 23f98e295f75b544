"""Synthetic X-ray phase-contrast images of a 2D frame, made as the experiment made its images
(PHYSICS.md section 9; docs/pci.md).

A parallel monochromatic beam crosses the sample along z, perpendicular to the 2D slab (x, y);
the sample imprints t(x, y) = exp(-i k (delta/rho) P - k (beta/rho) P), P = int rho dz the
projected density; the field travels z to the detector in free space (angular spectrum); the
detector records the intensity blurred by its resolution. Every function here is plain numpy on
arrays, units in the names (um, g/cm^3, keV, mm; P in g/cm^2).

Sources: Henke, Gullikson & Davis, At. Data Nucl. Data Tables 54, 181 (1993) and the CXRO X-ray
data booklet, section 1.7 (optical constants from f1, f2); Goodman, Introduction to Fourier
Optics, 3rd ed. (2005), section 3.10 (angular spectrum); Voelz & Roggemann, Appl. Opt. 48, 6132
(2009) (sampling of the transfer function); Dasch, Appl. Opt. 31, 1146 (1992) (onion-peeling
projection); Paganin, Coherent X-Ray Optics (2006), section 2.2 (transport of intensity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tishock.kernels import smoothing

#: h c in keV nm (CODATA 2018)
HC_KEV_NM = 1.239841984
#: classical electron radius, cm (CODATA 2018)
R_E_CM = 2.8179403262e-13
#: Avogadro's number, 1/mol
N_A = 6.02214076e23
#: the experiment (the paper, "Compact Phase-Contrast Imaging"): 7 keV, LiF detector 110 mm behind
#: the target resolving 0.4 um (FWHM), beam FWHM 600 um at the sample, 1500 um of diamond along it
E_KEV, DISTANCE_MM, DETECTOR_FWHM_UM, BEAM_FWHM_UM, THICKNESS_UM = 7.0, 110.0, 0.4, 600.0, 1500.0
GEOMETRIES = ("plane", "axisymmetric")
#: find_fronts's rules: "pattern" (sharp fronts by their Fresnel pattern, others by the light's
#: displacement) or "ramp" (the same, with the forward model of finite-width fronts between them)
FRONT_RULES = ("pattern", "ramp")


# ----------------------------------------------------------------------------- optical constants

def wavelength_nm(E_keV: float) -> float:
    """lambda = h c / E (1.23984 nm keV / E): 0.17712 nm at 7 keV."""
    return HC_KEV_NM / E_keV


def optical_constants(formula: str, E_keV: float) -> tuple[float, float]:
    """(delta/rho, beta/rho) in cm^3/g of a compound at photon energy E (keV), from the Henke
    tables' atomic scattering factors f1, f2 (CXRO data booklet, section 1.7):

        delta = r_e lambda^2 N_A rho / (2 pi) * sum_j n_j f1_j / sum_j n_j A_j,   beta likewise with f2

    n_j atoms of atomic mass A_j (g/mol) per formula unit. The f1, f2 (Henke et al. 1993, CXRO's
    updated files) and the masses come from the ``periodictable`` package. Carbon at 7 keV:
    f1 = 6.0247, f2 = 0.01306, delta/rho = 4.250e-6, beta/rho = 9.21e-9 (PHYSICS.md section 9).
    """
    import periodictable

    lam_cm = wavelength_nm(E_keV) * 1e-7
    atoms = periodictable.formula(formula).atoms
    if not atoms:
        raise ValueError(f"material={formula!r} is not allowed; give a chemical formula such as C or LiF")
    f1 = f2 = mass = 0.0
    for element, n in atoms.items():
        a, b = element.xray.scattering_factors(energy=E_keV)
        if not (np.isfinite(a) and np.isfinite(b)):
            raise ValueError(f"E_keV={E_keV!r} is not allowed for {element}: the Henke tables span 0.03-30 keV")
        f1, f2, mass = f1 + n * float(a), f2 + n * float(b), mass + n * element.mass
    scale = R_E_CM * lam_cm ** 2 * N_A / (2.0 * math.pi * mass)
    return scale * f1, scale * f2


def mu_per_rho_cm2_g(beta_per_rho_cm3_g: float, E_keV: float) -> float:
    """Mass attenuation by photoabsorption, mu/rho = 4 pi (beta/rho) / lambda (cm^2/g): 6.54 for
    carbon at 7 keV."""
    return 4.0 * math.pi * beta_per_rho_cm3_g / (wavelength_nm(E_keV) * 1e-7)


# ----------------------------------------------------------------------- the field on a grid

def grid_density(x_um, y_um, rho_g_cc, mass_gcc_um2, h_factor: float,
                 x_grid_um, y_grid_um, chunk: int = 4_000_000) -> np.ndarray:
    """The particles' density on the grid (len(y_grid), len(x_grid)) by the SPH kernel,
    Shepard-normalised (Monaghan, Rep. Prog. Phys. 68, 1703 (2005), eq. 2.3):

        rho(r) = sum_j V_j rho_j W(r - r_j, h_j) / sum_j V_j W(r - r_j, h_j)

    with the code's cubic spline W (support 2 h), V_j = m_j / rho_j, D_j = sqrt(V_j) and
    h_j = h_factor D_j; m_j (g/cm^3 um^2, per unit length along z) one per particle or one for
    all. The normalisation keeps a uniform field exact on a disordered set. Grid points no
    particle reaches are NaN. The grids must be uniform.
    """
    x_grid_um, y_grid_um = np.asarray(x_grid_um, float), np.asarray(y_grid_um, float)
    dx, dy = x_grid_um[1] - x_grid_um[0], y_grid_um[1] - y_grid_um[0]
    V = np.broadcast_to(np.asarray(mass_gcc_um2, float), np.shape(rho_g_cc)) / np.asarray(rho_g_cc, float)
    h = h_factor * np.sqrt(V)
    reach = smoothing.SUPPORT * h
    near = ((x_um > x_grid_um[0] - reach) & (x_um < x_grid_um[-1] + reach)
            & (y_um > y_grid_um[0] - reach) & (y_um < y_grid_um[-1] + reach))
    x, y, rho, V, h = x_um[near], y_um[near], np.asarray(rho_g_cc, float)[near], V[near], h[near]
    ix0, iy0 = np.rint((x - x_grid_um[0]) / dx).astype(int), np.rint((y - y_grid_um[0]) / dy).astype(int)
    nx_off, ny_off = int(np.ceil(reach.max() / dx)) if len(h) else 0, int(np.ceil(reach.max() / dy)) if len(h) else 0
    ox, oy = np.meshgrid(np.arange(-nx_off, nx_off + 1), np.arange(-ny_off, ny_off + 1))
    ox, oy = ox.ravel(), oy.ravel()
    num = np.zeros(len(y_grid_um) * len(x_grid_um))
    den = np.zeros_like(num)
    step = max(1, chunk // max(len(x), 1))
    for k in range(0, len(ox), step):
        gx = ix0[:, None] + ox[None, k:k + step]
        gy = iy0[:, None] + oy[None, k:k + step]
        r = np.hypot(x_grid_um[0] + gx * dx - x[:, None], y_grid_um[0] + gy * dy - y[:, None])
        w = V[:, None] * smoothing.cubic_spline(r, h[:, None], 2)
        ok = (gx >= 0) & (gx < len(x_grid_um)) & (gy >= 0) & (gy < len(y_grid_um)) & (w > 0)
        flat = (gy * len(x_grid_um) + gx)[ok]
        num += np.bincount(flat, (w * rho[:, None])[ok], minlength=len(num))
        den += np.bincount(flat, w[ok], minlength=len(num))
    with np.errstate(invalid="ignore", divide="ignore"):
        out = np.where(den > 0, num / den, np.nan)
    return out.reshape(len(y_grid_um), len(x_grid_um))


# ------------------------------------------------------------------------------- projection

def project_plane(rho_g_cc, thickness_um: float) -> np.ndarray:
    """P = int rho dz = rho L (g/cm^2): the field uniform along the beam over the thickness L."""
    return np.asarray(rho_g_cc) * thickness_um * 1e-4


def abel_matrix(r_um, dr_um: float, x_um) -> np.ndarray:
    """A (len(x), len(r)): the chord lengths (um) of the line at distance |x| from the axis through
    the annuli [r_k - dr/2, r_k + dr/2] (onion peeling, Dasch 1992):

        A_ik = 2 (sqrt(max(r_out^2 - x_i^2, 0)) - sqrt(max(r_in^2 - x_i^2, 0)))

    so that int f(sqrt(x^2 + z^2)) dz = sum_k A_ik f_k for f constant on each annulus."""
    x2 = np.asarray(x_um, float)[:, None] ** 2
    r = np.asarray(r_um, float)[None, :]
    r_in, r_out = np.maximum(r - 0.5 * dr_um, 0.0), r + 0.5 * dr_um
    return 2.0 * (np.sqrt(np.maximum(r_out ** 2 - x2, 0.0)) - np.sqrt(np.maximum(r_in ** 2 - x2, 0.0)))


def project_axisymmetric(rho_g_cc, r_um, x_um, rho0_g_cc: float, thickness_um: float) -> np.ndarray:
    """P(x, y) = rho0 L + int (rho(r, y) - rho0) dz, r = sqrt(x^2 + z^2) (g/cm^2) at the distances
    x_um from the axis: the field rho (y, r) on the radii r_um (uniform, from the axis out) taken as
    the r-y field of a round spot and projected by the forward Abel transform (abel_matrix). This
    approximates the round spot by the plane-strain slab (a slab's lateral release is not a round
    spot's). Beyond the field's radius the sample is at rest (rho0), out to the thickness L."""
    r = np.asarray(r_um, float)
    if r[-1] > 0.5 * thickness_um:
        raise ValueError(f"the field's radius {r[-1]:.1f} um exceeds half the thickness along the beam "
                         f"({0.5 * thickness_um:g} um)")
    excess = np.asarray(rho_g_cc, float) - rho0_g_cc
    return (rho0_g_cc * thickness_um + excess @ abel_matrix(r, r[1] - r[0], x_um).T) * 1e-4


def transmission(P_g_cm2, delta_per_rho_cm3_g: float, beta_per_rho_cm3_g: float, E_keV: float) -> np.ndarray:
    """t = exp(-i k (delta/rho) P - k (beta/rho) P), k = 2 pi / lambda (PHYSICS.md section 9)."""
    k_per_cm = 2.0 * math.pi / (wavelength_nm(E_keV) * 1e-7)
    P = np.asarray(P_g_cm2, float)
    return np.exp(-k_per_cm * P * (1j * delta_per_rho_cm3_g + beta_per_rho_cm3_g))


# ------------------------------------------------------------------------------ propagation

def _frequencies(shape, dx_um: float, dy_um: float):
    """(fy, fx) in 1/um, broadcastable to `shape` = (ny, nx)."""
    return np.fft.fftfreq(shape[0], dy_um)[:, None], np.fft.fftfreq(shape[1], dx_um)[None, :]


def propagate(u, dx_um: float, dy_um: float, E_keV: float, z_mm: float) -> np.ndarray:
    """Free-space Fresnel propagation by the angular-spectrum transfer function (Goodman 2005,
    eq. 4-21), U_z = F^-1{F{u} H}, H = exp(-i pi lambda z (fx^2 + fy^2)), on the periodic grid of
    u (ny, nx): the caller pads the field (pad_px) so that nothing wraps around. The transfer
    function is unitary: the mean intensity is kept."""
    return propagate_lambda_z(u, dx_um, dy_um, wavelength_nm(E_keV) * 1e-3 * z_mm * 1e3)


def propagate_lambda_z(u, dx_um: float, dy_um: float, lambda_z_um2: float) -> np.ndarray:
    """propagate, given the product lambda z (um^2) alone (on which the Fresnel pattern depends)."""
    fy, fx = _frequencies(np.shape(u), dx_um, dy_um)
    return np.fft.ifft2(np.fft.fft2(u) * np.exp(-1j * math.pi * lambda_z_um2 * (fx ** 2 + fy ** 2)))


def pad_px(E_keV: float, z_mm: float, d_um: float) -> int:
    """Padding (pixels, each side) of a grid of spacing d: lambda z / (2 d), the largest lateral
    shift lambda z f_max (f_max = 1/(2 d)) the grid can represent. The padded window is then at
    least lambda z / d, where the transfer function is sampled without aliasing (Voelz &
    Roggemann 2009): 390 um at 7 keV, 110 mm and d = 0.05 um."""
    return int(math.ceil(wavelength_nm(E_keV) * 1e-3 * z_mm * 1e3 / (2.0 * d_um * d_um)))


def gaussian_blur(image, dx_um: float, dy_um: float, fwhm_um: float) -> np.ndarray:
    """The image convolved with a Gaussian of this FWHM (sigma = FWHM / sqrt(8 ln 2); 0.17 um for
    the detector's 0.4 um), by its transfer function exp(-2 pi^2 sigma^2 f^2) (periodic grid)."""
    sigma = fwhm_um / math.sqrt(8.0 * math.log(2.0))
    fy, fx = _frequencies(np.shape(image), dx_um, dy_um)
    return np.fft.ifft2(np.fft.fft2(image) * np.exp(-2.0 * math.pi ** 2 * sigma ** 2 * (fx ** 2 + fy ** 2))).real


def beam_intensity(x_um, y_um, centre_um: tuple[float, float], fwhm_um: float) -> np.ndarray:
    """The beam's Gaussian profile, I = exp(-4 ln 2 ((x - xc)^2 + (y - yc)^2) / FWHM^2), (ny, nx)."""
    x = np.asarray(x_um, float)[None, :] - centre_um[0]
    y = np.asarray(y_um, float)[:, None] - centre_um[1]
    return np.exp(-4.0 * math.log(2.0) * (x ** 2 + y ** 2) / fwhm_um ** 2)


def spectrum(E_keV: float, bandwidth: float, n: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """(energies keV, weights summing to 1) of a Gaussian spectrum of relative FWHM `bandwidth`
    by Gauss-Hermite quadrature (n nodes); one node for a monochromatic beam (bandwidth 0)."""
    if bandwidth == 0:
        return np.array([E_keV]), np.array([1.0])
    nodes, weights = np.polynomial.hermite_e.hermegauss(n)
    sigma = bandwidth / math.sqrt(8.0 * math.log(2.0))
    return E_keV * (1.0 + sigma * nodes), weights / weights.sum()


def periodic_join(P, n_px: int, axis: int) -> np.ndarray:
    """P with its outer n_px pixels at both ends of `axis` blended (raised cosine) into the mean of
    its two end values, so that the periodic grid of the propagation sees no step at the seam
    (which would diffract into the window). The blend's gradient is gentle: its deflection stays in
    the padding."""
    P = np.moveaxis(np.array(P, dtype=float), axis, 0)
    if n_px < 1:
        return np.moveaxis(P, 0, axis)
    seam = 0.5 * (P[0] + P[-1])
    s = 0.5 * (1.0 - np.cos(math.pi * (1.0 - np.arange(n_px) / n_px)))  # 1 at the end, 0 inside
    shape = (n_px,) + (1,) * (P.ndim - 1)
    P[:n_px] += s.reshape(shape) * (seam - P[:n_px])
    P[-n_px:] += s[::-1].reshape(shape) * (seam - P[-n_px:])
    return np.moveaxis(P, 0, axis)


@dataclass(frozen=True)
class Optics:
    """What the image depends on besides the sample (units in the names); defaults: the paper."""

    E_keV: float = E_KEV
    z_mm: float = DISTANCE_MM
    geometry: str = "axisymmetric"  # the round spot; "plane" puts the fronts off (docs/pci.md)
    thickness_um: float = THICKNESS_UM
    material: str = "C"
    beam_fwhm_um: float = BEAM_FWHM_UM
    detector_fwhm_um: float = DETECTOR_FWHM_UM
    bandwidth: float = 0.0  # relative FWHM of the spectrum (SASE XFEL ~ 5e-3)
    dy_um: float = 0.05
    dx_um: float = 0.25


@dataclass(frozen=True)
class Sample:
    """A 2D frame's particles as the projection needs them: positions (um), density (g/cm^3),
    mass (g/cm^3 um^2, per unit length along z), the lattice (D0 um, rho0 g/cm^3, h_factor), the
    spot axis x (um) and the highest point of the piston layer (um; -inf without one)."""

    x_um: np.ndarray
    y_um: np.ndarray
    rho_g_cc: np.ndarray
    mass_gcc_um2: np.ndarray
    D0_um: float
    rho0_g_cc: float
    h_factor: float
    axis_x_um: float
    piston_top_um: float = -np.inf

    def interior_um(self) -> tuple[float, float, float, float]:
        """(x0, x1, y0, y1): the particles' extent less one kernel support (2 h) at each side,
        where the SPH field is not cut by a face; along y it starts a support past the piston
        layer's highest point (the driven face moves into the sample, and the ground the piston
        has left behind it holds no particle)."""
        m = 2.0 * smoothing.SUPPORT * 0.5 * self.h_factor * self.D0_um
        return (float(self.x_um.min()) + m, float(self.x_um.max()) - m,
                max(float(self.y_um.min()), self.piston_top_um) + m, float(self.y_um.max()) - m)


def _axis_grid(lo_um: float, hi_um: float, d_um: float, pad: int) -> np.ndarray:
    """A uniform grid from lo to hi (spacing d) with `pad` points more on each side."""
    n = int(round((hi_um - lo_um) / d_um)) + 1
    return lo_um + d_um * np.arange(-pad, n + pad)


def projected_density(sample: Sample, x_um, y_um, optics: Optics) -> np.ndarray:
    """P (g/cm^2) on the grid (y, x): the SPH field on the grid points inside the sample's interior
    (outside it, the value at the nearest interior point: the sample goes on beyond the
    simulated one, and its faces are not imaged), projected along the beam. Grid rows at the
    interior's start that no particle reaches (a gap between the piston and the face) count as
    outside it; a void further in is refused by a ValueError that says where."""
    x0, x1, y0, y1 = sample.interior_um()
    if optics.geometry == "axisymmetric":  # the field over the whole radius, for the Abel sum
        r_max = min(x1 - sample.axis_x_um, sample.axis_x_um - x0)
        xs = sample.axis_x_um + optics.dx_um * np.arange(int(r_max / optics.dx_um) + 1)
    else:
        xs = x_um[(x_um >= x0) & (x_um <= x1)]
    ys = y_um[(y_um >= y0) & (y_um <= y1)]
    rho = grid_density(sample.x_um, sample.y_um, sample.rho_g_cc, sample.mass_gcc_um2, sample.h_factor, xs, ys)
    # rows at the window's start that no particle reaches lie in a gap opened between the piston
    # and the sample's face (the face leaves the piston as the drive falls): outside the sample
    start = int(np.argmax(~np.isnan(rho).any(axis=1)))
    ys, rho = ys[start:], rho[start:]
    if np.isnan(rho).any():
        rows = ys[np.isnan(rho).any(axis=1)]
        raise ValueError(f"the sample has a void (no particle within a kernel support) at y = {rows.min():.2f}-"
                         f"{rows.max():.2f} um inside the window: a window that leaves it out images the rest")
    y_pad = (int(np.searchsorted(y_um, ys[0])), len(y_um) - int(np.searchsorted(y_um, ys[0])) - len(ys))
    if optics.geometry == "axisymmetric":
        P = project_axisymmetric(rho, xs - sample.axis_x_um, x_um - sample.axis_x_um, sample.rho0_g_cc,
                                 optics.thickness_um)
        return np.pad(P, (y_pad, (0, 0)), mode="edge")
    x_lo = int(np.searchsorted(x_um, xs[0]))
    return np.pad(project_plane(rho, optics.thickness_um), (y_pad, (x_lo, len(x_um) - x_lo - len(xs))), mode="edge")


@dataclass(frozen=True)
class Image:
    """A synthetic detector image over the window: intensity relative to the incident beam's peak
    (``intensity``) and to the flat field, the beam through the sample at rest (``relative``)."""

    x_um: np.ndarray
    y_um: np.ndarray
    intensity: np.ndarray
    relative: np.ndarray
    transmission_at_rest: float
    phase_rad: np.ndarray  # the sample's phase -k (delta/rho) P on the window, at the centre energy


def synthetic_image(sample: Sample, window_um: tuple[float, float, float, float], optics: Optics) -> Image:
    """The detector image of the window (x0, x1, y0, y1) um: the projected density on the window
    padded by pad_px on each side, t = transmission(P) times the beam's amplitude (centred on the
    spot axis and the window's middle in y), propagated z, |U|^2 summed over the spectrum, the
    detector's blur; then the window cut out."""
    x0, x1, y0, y1 = window_um
    px, py = pad_px(optics.E_keV, optics.z_mm, optics.dx_um), pad_px(optics.E_keV, optics.z_mm, optics.dy_um)
    x, y = _axis_grid(x0, x1, optics.dx_um, px), _axis_grid(y0, y1, optics.dy_um, py)
    P = periodic_join(periodic_join(projected_density(sample, x, y, optics), py // 2, 0), px // 2, 1)
    amplitude = np.sqrt(beam_intensity(x, y, (sample.axis_x_um, 0.5 * (y0 + y1)), optics.beam_fwhm_um))
    intensity = np.zeros_like(P)
    for E, w in zip(*spectrum(optics.E_keV, optics.bandwidth)):
        delta, beta = optical_constants(optics.material, E)
        U = propagate(amplitude * transmission(P, delta, beta, E), optics.dx_um, optics.dy_um, E, optics.z_mm)
        intensity += w * np.abs(U) ** 2
    intensity = gaussian_blur(intensity, optics.dx_um, optics.dy_um, optics.detector_fwhm_um)
    delta, beta = optical_constants(optics.material, optics.E_keV)
    T0 = float(np.abs(transmission(sample.rho0_g_cc * optics.thickness_um * 1e-4, delta, beta, optics.E_keV)) ** 2)
    cut = (slice(py, len(y) - py), slice(px, len(x) - px))
    flat = amplitude[cut] ** 2 * T0
    phase = -2.0 * math.pi / (wavelength_nm(optics.E_keV) * 1e-7) * delta * P[cut]
    return Image(x[px:len(x) - px], y[py:len(y) - py], intensity[cut], intensity[cut] / flat, T0, phase)


def sample_from_frame(points, data: dict, D0_um: float, rho0_g_cc: float, h_factor: float,
                      axis_x_um: float, mirrored: bool, rings: bool = False) -> Sample:
    """The Sample of a frame (tishock.io.read_frame): every particle, piston rows included (they
    carry the field up to the driven face; the interior starts past their highest point); a half
    slab (`mirrored`) with its mirror image in the plane x = axis_x_um, so the whole spot is
    imaged. Each particle's mass is the frame's ``mass`` field (g/cm^3 um^2); a frame written
    before frames held it gets the scene's one mass, rho0 D0^2 (one lattice at rho0). An rz run's
    frame (``rings``: x = r, the axis at axis_x_um = 0) holds ring masses (g/cm^3 um^3), which the
    r-z field takes per radian and unit radius, m/(2 pi r): the field projected is the rz run's own."""
    x, y, rho = points[:, 0], points[:, 1], np.asarray(data["rho_gcc"], float)
    if "mass" in data:
        mass = np.asarray(data["mass"], float)
        if not np.all(mass > 0):
            raise ValueError(f"the frame's mass field has {int(np.count_nonzero(~(mass > 0)))} values that are not "
                             "> 0; every particle's mass (g/cm^3 um^2) must be > 0")
        if rings:
            mass = mass / (2.0 * np.pi * np.abs(x - axis_x_um))
    else:
        mass = np.full(len(x), rho0_g_cc * D0_um ** 2)
    piston = np.asarray(data["piston"]) != 0 if "piston" in data else np.zeros(len(x), bool)
    top = float(y[piston].max()) if piston.any() else -np.inf
    if mirrored:
        x, y = np.concatenate([x, 2.0 * axis_x_um - x]), np.concatenate([y, y])
        rho, mass = np.concatenate([rho, rho]), np.concatenate([mass, mass])
    return Sample(x, y, rho, mass, D0_um, rho0_g_cc, h_factor, axis_x_um, top)


# ------------------------------------------------------------------------- lineouts and fronts

def lineout(image, x_um, centre_x_um: float, band_um: float) -> np.ndarray:
    """The mean along x of the image's columns with |x - centre| <= band/2: a lineout along y (as
    the paper's figures take them in a rectangle)."""
    cols = np.abs(np.asarray(x_um) - centre_x_um) <= 0.5 * band_um + 1e-9
    if not np.any(cols):
        raise ValueError(f"no image column within {band_um:g}/2 um of x = {centre_x_um:g} um")
    return np.asarray(image, float)[:, cols].mean(axis=1)


def displacement_um(y_um, I, reference_um: float) -> np.ndarray:
    """The light's displacement along +y that a flat-field-corrected lineout shows, by the
    conservation of the flux (geometric optics; the transport-of-intensity equation in the weak
    limit, Paganin 2006, section 2.2):

        E(Y) = int_Y^inf (I / b - 1) dY' = (lambda z / 2 pi) dphi/dy at the source y0 = Y - E(Y)

    b the lineout's level at its undisturbed end (the median over its last reference_um, largest
    y, ahead of the fronts). A front (density falling toward +y) bends the X-rays toward +y by
    (lambda z / 2 pi) |dphi/dy|, the most where it is steepest. Exact while rays do not cross
    (a strong gradient over a wide front makes caustics: the plane geometry of docs/pci.md); the
    absorption of the shocked material adds a slope behind each front."""
    y, I = np.asarray(y_um, float), np.asarray(I, float)
    dy = y[1] - y[0]
    b = float(np.median(I[y >= y[-1] - reference_um]))
    return np.cumsum(((I / b - 1.0) * dy)[::-1])[::-1]


def ray_crossing_number(y_um, phase_rad, lambda_z_um2: float) -> float:
    """N = max over y of -(lambda z / 2 pi) d^2 phi / dy^2 of a phase profile along y: a ray from y
    lands at Y = y + (lambda z / 2 pi) dphi/dy (geometric optics), and rays cross (caustics; the
    displacement rule's flux conservation no longer maps Y to one source) where dY/dy < 0, i.e.
    where N > 1 (Paganin 2006, section 2.2: the transport-of-intensity equation needs
    dY/dy > 0). A front of Delta phi over a width w has N ~ (lambda z / 2 pi) Delta phi / w^2."""
    y, phi = np.asarray(y_um, float), np.asarray(phase_rad, float)
    return float(np.max(-np.gradient(np.gradient(phi, y), y)) * lambda_z_um2 / (2.0 * math.pi))


#: a front's displacement peak must rise this much (um) above the lowest displacement between it
#: and the next higher peak (or the lineout's undisturbed end)
MIN_PROMINENCE_UM = 0.2


def _peaks(E: np.ndarray, min_prominence: float) -> list[int]:
    """Indices of the local maxima of E that stand min_prominence above the lowest E between
    them and any higher point (or the array's ends), from the largest index down."""
    k = np.flatnonzero((E[1:-1] > E[:-2]) & (E[1:-1] >= E[2:])) + 1
    out = []
    for i in k[::-1]:
        higher_right = np.flatnonzero(E[i + 1:] > E[i])
        higher_left = np.flatnonzero(E[:i] > E[i])
        right = E[i:i + 1 + higher_right[0] + 1] if len(higher_right) else E[i:]
        left = E[higher_left[-1]:i + 1] if len(higher_left) else E[:i + 1]
        if E[i] - max(right.min(), left.min()) >= min_prominence:
            out.append(int(i))
    return out


def fresnel_edge_field(s_um, lambda_z_um2: float, ds_um: float = 0.005) -> np.ndarray:
    """The field a distance z behind a straight edge that transmits s > 0 (unit plane wave), in
    the convention of propagate (Fresnel kernel h(s) = exp(i pi s^2 / (lambda z)) / sqrt(i lambda z),
    the inverse transform of H; Born & Wolf, Principles of Optics, section 8.7; Goodman 2005,
    eq. 4-17):

        G(s) = 1/2 + (1 / sqrt(i lambda z)) int_0^s exp(i pi t^2 / (lambda z)) dt

    (1/2 at the edge, 1 far on the open side, 0 far behind the screen), the Fresnel integrals taken
    by the trapezoid rule on steps of ds_um (the chirp's period at 30 um is 0.65 um for lambda z =
    19.5 um^2)."""
    s = np.asarray(s_um, float)
    t = np.arange(0.0, np.abs(s).max() + 2.0 * ds_um, ds_um)
    k = np.exp(1j * math.pi * t ** 2 / lambda_z_um2) / np.sqrt(1j * lambda_z_um2)
    c = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * ds_um)])
    a = np.abs(s)
    return 0.5 + np.sign(s) * (np.interp(a, t, c.real) + 1j * np.interp(a, t, c.imag))


@dataclass(frozen=True)
class EdgeModel:
    """The sharp-front model's terms on a table of distances s (um) from the edge, each blurred
    as the lineout is: Re G, Im G, |G|^2, Re K, Im K, Re G K*, Im G K*, with G the edge field
    (fresnel_edge_field) and K = sqrt(lambda z) h(s) = exp(i pi s^2 / lambda z) / sqrt(i) the
    field of the light missing from a thin ramp at the edge (unit |K|)."""

    s_um: np.ndarray
    terms: np.ndarray  # (7, len(s_um))

    @classmethod
    def build(cls, lambda_z_um2: float, blur_fwhm_um: float, half_um: float, ds_um: float = 0.005) -> "EdgeModel":
        """The table over |s| <= half_um + 2 um, blurred by a Gaussian of blur_fwhm_um."""
        s = ds_um * np.arange(-int((half_um + 2.0) / ds_um), int((half_um + 2.0) / ds_um) + 1)
        G = fresnel_edge_field(s, lambda_z_um2, ds_um)
        K = np.exp(1j * math.pi * s ** 2 / lambda_z_um2) / np.sqrt(1j)
        raw = np.stack([G.real, G.imag, np.abs(G) ** 2, K.real, K.imag, (G * K.conj()).real, (G * K.conj()).imag])
        # the blur acts along s only (x frequency 0); the table's periodic seam lies 2 um past any use
        return cls(s, gaussian_blur(raw.T, math.inf, ds_um, blur_fwhm_um).T)

    def at(self, s_um) -> np.ndarray:
        """The terms at distances s_um from the edge, (7, len(s_um))."""
        return np.stack([np.interp(s_um, self.s_um, f) for f in self.terms])


def _edge_intensity(p, B):
    """(model, Jacobian (n, 5)) of the sharp front's blurred intensity with p = (c, Re a, Im a,
    Re b, Im b): I = c <|1 + a G + b K|^2> (<> the blur) expanded on the terms B of EdgeModel."""
    c, ar, ai, br, bi = p
    f = (1.0 + 2 * ar * B[0] - 2 * ai * B[1] + (ar * ar + ai * ai) * B[2] + 2 * br * B[3] - 2 * bi * B[4]
         + (br * br + bi * bi) + 2 * (ar * br + ai * bi) * B[5] - 2 * (ai * br - ar * bi) * B[6])
    J = np.stack([f, c * (2 * B[0] + 2 * ar * B[2] + 2 * br * B[5] + 2 * bi * B[6]),
                  c * (-2 * B[1] + 2 * ai * B[2] + 2 * bi * B[5] - 2 * br * B[6]),
                  c * (2 * B[3] + 2 * br + 2 * ar * B[5] - 2 * ai * B[6]),
                  c * (-2 * B[4] + 2 * bi + 2 * ai * B[5] + 2 * ar * B[6])], axis=1)
    return c * f, J


def fit_sharp_front(y_um, I, y_edge_um: float, model: EdgeModel, iterations: int = 30) -> tuple[float, float, np.ndarray]:
    """(linear residual, residual, p) of a sharp front at y_edge fitted to the lineout I(y): the
    field behind a front much narrower than sqrt(lambda z) is, to first order in its width,

        U = 1 + a G(y - y_e) + b K(y - y_e),   a = tau exp(i dphi) - 1

    (G the straight-edge field: the step of the transmission from 1 to tau exp(i dphi); K the
    light that crossed the front's ramp, removed or moved by it; Born & Wolf section 8.7), and
    I = c <|U|^2>. The linear residual fits the seven terms of <|U|^2> with free coefficients;
    the residual fits c, a, b themselves (Levenberg-Marquardt from the linear fit), so that a
    pattern the edge cannot make is not taken for one. Residuals are the fraction of the
    lineout's variance about its mean left unexplained, over the points given; both are inf
    where the lineout is flat there (no edge to fit: a clipped or constant stretch)."""
    y, d = np.asarray(y_um, float), np.asarray(I, float)
    var = float((d - d.mean()) @ (d - d.mean()))
    if var == 0.0:
        return math.inf, math.inf, np.array([d.mean(), 0.0, 0.0, 0.0, 0.0])
    B = model.at(y - y_edge_um)
    A = np.column_stack([np.ones_like(y), *B])
    coef = np.linalg.lstsq(A, d, rcond=None)[0]
    lin = float(np.sum((d - A @ coef) ** 2)) / var
    c = coef[0]
    p = np.array([c, coef[1] / (2 * c), -coef[2] / (2 * c), coef[4] / (2 * c), -coef[5] / (2 * c)])
    m, J = _edge_intensity(p, B)
    r = d - m
    cost, damping = float(r @ r), 1e-3
    for _ in range(iterations):
        H = J.T @ J
        trial = p + np.linalg.solve(H + damping * np.diag(np.diag(H)), J.T @ r)
        m2, J2 = _edge_intensity(trial, B)
        cost2 = float(np.sum((d - m2) ** 2))
        if cost2 < cost:
            p, J, r, cost, damping = trial, J2, d - m2, cost2, damping * 0.3
        else:
            damping *= 10.0
    return lin, cost / var, p


#: a sharp front's model must leave less than this fraction of the lineout's variance within
#: +-EDGE_HALF_WINDOW sqrt(lambda z) unexplained (measured: < 6e-3 for fronts up to 0.3 um wide and
#: 3-30 rad, > 3e-2 for the caustics of fronts 1-6 um wide that the model fits worst; docs/pci.md)
MAX_EDGE_RESIDUAL = 0.01
#: a sharp front's transmission step |tau exp(i dphi) - 1| must be at least this (a flat lineout
#: fits any edge with a = 0)
MIN_EDGE_STEP = 0.05
#: the sharp-front fit's half window, in sqrt(lambda z): the fringes of +-2 sqrt(lambda z) (the
#: spurious displacement peaks lie within 1.5 sqrt(lambda z) of the edge)
EDGE_HALF_WINDOW = 2.0


def lineout_blur_fwhm_um(detector_fwhm_um: float, dy_um: float) -> float:
    """The FWHM of the blur a lineout of spacing dy shows: the detector's Gaussian and a pixel's
    width (a box of dy, variance dy^2 / 12) added in variance."""
    return math.sqrt(detector_fwhm_um ** 2 + 8.0 * math.log(2.0) * dy_um ** 2 / 12.0)


def find_sharp_fronts(y_um, I, sqrt_lambda_z_um: float, detector_fwhm_um: float = DETECTOR_FWHM_UM) -> list[dict]:
    """Sharp fronts (much narrower than sqrt(lambda z)) in a lineout, by their Fresnel pattern
    (fit_sharp_front) rather than a geometric displacement, which they do not have: the light
    crossing a front of tens of rad over < 0.3 um is bent out of the image, and the pattern
    left depends on dphi mod 2 pi only. The edge model is slid along the lineout (window
    +-EDGE_HALF_WINDOW sqrt(lambda z)); each local minimum of the linear residual, placed to a
    fraction of a sample by a parabola through its neighbours, is fitted with c, a, b and kept if
    its residual is below MAX_EDGE_RESIDUAL and its step |a| at least MIN_EDGE_STEP; of two within
    one window the better fit stays. The terms are blurred by the detector (detector_fwhm_um) and
    by the lineout's sampling (a pixel of the spacing dy integrates: sigma^2 + dy^2 / 12).
    Returns [{"y_um", "residual", "transmission_ratio" (tau^2, ahead / behind),
    "phase_step_mod_2pi_rad", "pattern" (the fitted <|U|^2> over the whole lineout)}], largest y
    first."""
    y, I = np.asarray(y_um, float), np.asarray(I, float)
    dy = y[1] - y[0]
    half = EDGE_HALF_WINDOW * sqrt_lambda_z_um
    n = int(round(half / dy))
    if len(y) < 2 * n + 3:
        return []
    model = EdgeModel.build(sqrt_lambda_z_um ** 2, lineout_blur_fwhm_um(detector_fwhm_um, dy), float(y[-1] - y[0]) + dy)
    windows = [slice(j - n, j + n + 1) for j in range(n, len(y) - n)]
    lin = np.array([fit_sharp_front(y[w], I[w], y[j], model, iterations=0)[0] for j, w in zip(range(n, len(y) - n), windows)])
    found = []
    for k in range(1, len(lin) - 1):
        if not (lin[k] <= lin[k - 1] and lin[k] < lin[k + 1]):
            continue
        curve = lin[k - 1] - 2 * lin[k] + lin[k + 1]
        shift = 0.5 * (lin[k - 1] - lin[k + 1]) / curve if math.isfinite(curve) and curve > 0 else 0.0
        y_e = y[k + n] + dy * float(np.clip(shift, -0.5, 0.5))
        _, residual, p = fit_sharp_front(y[windows[k]], I[windows[k]], y_e, model)
        one_plus_a = 1.0 + p[1] + 1j * p[2]
        if residual < MAX_EDGE_RESIDUAL and abs(one_plus_a - 1.0) >= MIN_EDGE_STEP:
            found.append({"y_um": float(y_e), "residual": float(residual),
                          "transmission_ratio": float(abs(one_plus_a) ** 2),
                          "phase_step_mod_2pi_rad": float(np.angle(one_plus_a) % (2 * math.pi)),
                          "pattern": _edge_intensity(p, model.at(y - y_e))[0] / p[0]})
    kept = []
    for f in sorted(found, key=lambda f: f["residual"]):
        if all(abs(f["y_um"] - g["y_um"]) > half for g in kept):
            kept.append(f)
    return sorted(kept, key=lambda f: -f["y_um"])


def erf(x):
    """The error function, |error| < 1.5e-7 (Abramowitz & Stegun, Handbook of Mathematical
    Functions (1964), 7.1.26), on numpy arrays."""
    x = np.asarray(x, float)
    t = 1.0 / (1.0 + 0.3275911 * np.abs(x))
    poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))))
    return np.sign(x) * (1.0 - poly * np.exp(-x * x))


#: the narrowest ramp the fit may take (um): a sharper one is a step on any detector
MIN_RAMP_WIDTH_UM = 0.01
#: the fit's bound on ln w (um) and ln dphi (rad): 8 mm, 3000 rad
LN_MAX_RAMP = 8.0
#: the ramp rule's starting table: half-widths w (um) and phase steps (rad) of one front
RAMP_WIDTHS_UM = (0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 4.5, 6.0)
RAMP_STEPS_RAD = (2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 45.0, 60.0, 90.0, 135.0, 200.0, 300.0)
#: at most this many ramp fronts are fitted together, tried from this many candidates, until the
#: residual is below RAMP_DONE
MAX_RAMP_FRONTS, RAMP_CANDIDATES, RAMP_DONE = 3, 6, 1e-3
#: a fitted front wider than this (um, twice the table's widest) is a smooth background, no front
MAX_RAMP_WIDTH_UM = 12.0
#: a further front is kept only if the joint fit with it leaves at most this fraction of the
#: residual without it
RAMP_GAIN = 0.5
#: the joint ramp fit must leave less than this fraction of the fitted span's variance (measured,
#: docs/pci.md: < 2e-3 for one front of any width and step in the tables, 0.016-0.04 for the two
#: fronts of 1D SPH columns at D = 0.25 and 1 um); otherwise the displacement rule is used
MAX_RAMP_RESIDUAL = 0.05


def _fft_length(n: int) -> int:
    """The smallest 2^a 3^b 5^c >= n with a >= 1 (a length the FFT takes fast)."""
    best = 2 ** math.ceil(math.log2(max(n, 2)))
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            m = p35 * 2 ** max(math.ceil(math.log2(n / p35)), 1)
            best = min(best, m)
            p35 *= 3
        p5 *= 5
    return best


def ramp_intensity(y_um, fronts, level: float, lambda_z_um2: float, blur_fwhm_um: float,
                   beta_over_delta: float) -> np.ndarray:
    """The relative intensity on the uniform grid y_um behind fronts [(y_k, w_k, dphi_k)] moving
    toward +y: the phase phi(y) = sum_k dphi_k (S_k - 1), S_k = (1 + erf((y - y_k) / w_k)) / 2
    (0 ahead of every front, the denser material behind each one dphi_k lower), the amplitude
    exp((beta/delta) phi) with it, propagated by propagate_lambda_z on the grid padded by
    lambda z / (2 dy) on each side (its seam blended, periodic_join), blurred (Gaussian of
    blur_fwhm_um), times the level. Exact for such fronts at any width and step: rays may cross,
    the Fresnel pattern and the deflected light are both in it."""
    y = np.asarray(y_um, float)
    dy = float(y[1] - y[0])
    total = _fft_length(len(y) + 2 * int(math.ceil(lambda_z_um2 / (2.0 * dy * dy))))
    pad = (total - len(y)) // 2
    yy = y[0] + dy * np.arange(-pad, total - pad)
    phi = np.zeros_like(yy)
    for y_k, w_k, dphi_k in fronts:
        phi -= dphi_k * 0.5 * (1.0 - erf((yy - y_k) / max(w_k, MIN_RAMP_WIDTH_UM)))
    u = np.exp(periodic_join(phi[:, None], pad // 2, 0) * (1j + beta_over_delta))
    I = gaussian_blur(np.abs(propagate_lambda_z(u, 1.0, dy, lambda_z_um2)) ** 2, 1.0, dy, blur_fwhm_um)[:, 0]
    return level * I[pad:pad + len(y)]


def _ramp_candidates(y, I, half_um: float, lambda_z_um2: float, blur_fwhm_um: float, beta_over_delta: float,
                     starts: int = 3) -> list[tuple[float, float, list[tuple[float, float]]]]:
    """[(residual, y_k, [(w, dphi), ...])]: one front matched to the lineout over +-half_um about
    each sample, for every (w, dphi) of the tables (the pattern of a front at the window's middle,
    shifted: one propagation per entry), at each local minimum along y of the best match, with
    the `starts` best entries there (the match has several minima in dphi); best first. The
    residual is the fraction of the window's variance left by the fitted level."""
    dy = float(y[1] - y[0])
    n = int(round(half_um / dy))
    if len(y) < 2 * n + 3:
        return []
    windows = np.lib.stride_tricks.sliding_window_view(I, 2 * n + 1)
    var = np.maximum(np.sum((windows - windows.mean(axis=1, keepdims=True)) ** 2, axis=1), 1e-300)
    ys = dy * np.arange(-n, n + 1)
    table = [(w, dphi) for w in RAMP_WIDTHS_UM for dphi in RAMP_STEPS_RAD]
    R = np.empty((len(table), len(windows)))
    for t, (w, dphi) in enumerate(table):
        T = ramp_intensity(ys, [(0.0, w, dphi)], 1.0, lambda_z_um2, blur_fwhm_um, beta_over_delta)
        c = windows @ T / (T @ T)
        R[t] = np.sum((windows - c[:, None] * T) ** 2, axis=1) / var
    best = R.min(axis=0)
    k = np.flatnonzero((best[1:-1] <= best[:-2]) & (best[1:-1] < best[2:])) + 1
    return sorted((float(best[i]), float(y[i + n]), [table[t] for t in np.argsort(R[:, i])[:starts]]) for i in k)


def fit_ramp_fronts(y_um, I, fronts, lambda_z_um2: float, blur_fwhm_um: float, beta_over_delta: float,
                    iterations: int = 25) -> tuple[list[tuple[float, float, float]], float, float]:
    """(fronts, level, residual): ramp_intensity fitted to the lineout I over y_um from the
    starting fronts [(y_k, w_k, dphi_k)], every front's position, ln w and ln dphi and the level
    together (Levenberg-Marquardt, forward-difference Jacobian). The residual is the fraction of
    the lineout's variance left unexplained."""
    y, d = np.asarray(y_um, float), np.asarray(I, float)
    var = float(np.sum((d - d.mean()) ** 2))

    def unpack(q):
        return [(q[3 * k], math.exp(min(q[3 * k + 1], LN_MAX_RAMP)), math.exp(min(q[3 * k + 2], LN_MAX_RAMP)))
                for k in range(len(fronts))], q[-1]

    def model(q):
        f, level = unpack(q)
        return ramp_intensity(y, f, level, lambda_z_um2, blur_fwhm_um, beta_over_delta)

    q = np.array([v for y_k, w_k, p_k in fronts for v in (y_k, math.log(w_k), math.log(p_k))]
                 + [float(np.median(d[y >= y[-1] - 0.1 * (y[-1] - y[0])]))])
    m = model(q)
    r = d - m
    cost, damping, h = float(r @ r), 1e-2, 1e-3
    for _ in range(iterations):
        J = np.stack([(model(q + h * e) - m) / h for e in np.eye(len(q))], axis=1)
        H = J.T @ J
        trial = q + np.linalg.solve(H + damping * np.diag(np.diag(H) + 1e-12), J.T @ r)
        m2 = model(trial)
        cost2 = float(np.sum((d - m2) ** 2))
        if cost2 < cost:
            converged = cost - cost2 < 1e-6 * cost
            q, m, r, cost, damping = trial, m2, d - m2, cost2, damping * 0.3
            if converged:
                break
        else:
            damping *= 10.0
            if damping > 1e8:
                break
    f, level = unpack(q)
    return f, float(level), cost / var


def find_ramp_fronts(y_um, I, sqrt_lambda_z_um: float, detector_fwhm_um: float = DETECTOR_FWHM_UM,
                     beta_over_delta: float | None = None) -> tuple[list[dict], float]:
    """Fronts of finite width w and any phase step (the ramp rule, docs/pci.md), where rays cross
    and neither the sharp-front pattern nor the displacement holds: the lineout fitted by the
    forward model ramp_intensity of a few fronts together. The candidates come from one front
    matched along the lineout (_ramp_candidates, windows of +-EDGE_HALF_WINDOW sqrt(lambda z));
    the best one is fitted, and each next candidate (of the RAMP_CANDIDATES best, none within 3 w
    of a better one; each fitted from its two best entries of the table) is added if the joint
    fit with it leaves at most RAMP_GAIN of the residual without it and no front of the fit is
    wider than MAX_RAMP_WIDTH_UM, up to MAX_RAMP_FRONTS or a residual below RAMP_DONE. The fit
    spans the whole lineout. beta_over_delta: the material's (default carbon at 7 keV). Returns ([{"y_um",
    "width_um", "phase_step_rad", "rule": "ramp"}], residual), largest y first; ([], inf) when
    no candidate is found."""
    y, I = np.asarray(y_um, float), np.asarray(I, float)
    if beta_over_delta is None:
        delta, beta = optical_constants("C", E_KEV)
        beta_over_delta = beta / delta
    dy = float(y[1] - y[0])
    lz = sqrt_lambda_z_um ** 2
    blur = lineout_blur_fwhm_um(detector_fwhm_um, dy)
    half = EDGE_HALF_WINDOW * sqrt_lambda_z_um
    distinct = []  # the candidates, none within 3 w of a better one
    for _, y_c, starts in _ramp_candidates(y, I, half, lz, blur, beta_over_delta, starts=2):
        if all(abs(y_c - y_d) >= 3.0 * max(starts[0][0], w_d) for y_d, w_d, _ in distinct):
            distinct.append((y_c, starts[0][0], starts))
    kept, residual = [], math.inf
    for y_c, _, starts in distinct[:RAMP_CANDIDATES]:
        if len(kept) == MAX_RAMP_FRONTS or residual < RAMP_DONE:
            break
        fronts, r_with = min((fit_ramp_fronts(y, I, kept + [(y_c, w, dphi)], lz, blur, beta_over_delta)[::2]
                              for w, dphi in starts), key=lambda fit: fit[1])
        if r_with <= RAMP_GAIN * residual and all(w_k <= MAX_RAMP_WIDTH_UM for _, w_k, _ in fronts):
            kept, residual = fronts, r_with
    return ([{"y_um": float(y_k), "width_um": float(w_k), "phase_step_rad": float(p_k), "rule": "ramp"}
             for y_k, w_k, p_k in sorted(kept, key=lambda f: -f[0])], residual)


#: a chirp of fringes holds at least this many consecutive intensity maxima (two more than its
#: law's two unknowns, so that the law is tested twice over)
MIN_FRINGES = 4


def intensity_maxima_um(y_um, I) -> np.ndarray:
    """y (um) of every local maximum of a lineout, placed to a fraction of a sample by a parabola
    through it and its neighbours; ascending."""
    y, I = np.asarray(y_um, float), np.asarray(I, float)
    k = np.flatnonzero((I[1:-1] > I[:-2]) & (I[1:-1] >= I[2:])) + 1
    curve = I[k - 1] - 2.0 * I[k] + I[k + 1]
    shift = np.where(curve < 0, 0.5 * (I[k - 1] - I[k + 1]) / np.where(curve < 0, curve, -1.0), 0.0)
    return y[k] + np.clip(shift, -0.5, 0.5) * (y[1] - y[0])


def fit_chirp(y_max_um, lambda_z_um2: float) -> tuple[float, float, float]:
    """(edge y_e um, order n0 of the first maximum, largest misfit um) of consecutive fringe
    maxima y_n (n = 0, 1, ...) fitted to the chirp of a diffracting edge,

        (y_n - y_e)^2 = 2 lambda z (n + n0),

    the fringes of the light an edge at y_e scatters, beating with the direct beam (Fresnel
    kernel phase pi s^2 / (lambda z); Born & Wolf, Principles of Optics, section 8.7: an opaque
    edge's maxima at v = s sqrt(2 / (lambda z)) = 1.22, 2.34, 3.08 give v^2 / 4 - n = 0.37 each,
    n0 = 0.37). The law is linear in 2 y_e and b = 2 lambda z n0 - y_e^2:
    y_n^2 - 2 lambda z n = 2 y_e y_n + b, solved by least squares; the misfit is inf where n0 < 0
    (no real root)."""
    y = np.asarray(y_max_um, float)
    n = np.arange(len(y), dtype=float)
    (a, b), *_ = np.linalg.lstsq(np.c_[y, np.ones_like(y)], y ** 2 - 2.0 * lambda_z_um2 * n, rcond=None)
    y_e = 0.5 * a
    c = b + y_e ** 2  # = 2 lambda z n0
    if c < 0:
        return y_e, c / (2.0 * lambda_z_um2), math.inf
    return y_e, c / (2.0 * lambda_z_um2), float(np.max(np.abs(y_e + np.sqrt(2.0 * lambda_z_um2 * n + c) - y)))


def fringe_chirps(y_um, I, lambda_z_um2: float) -> list[dict]:
    """The runs of consecutive intensity maxima of a lineout that follow one edge's chirp
    (fit_chirp) to within the lineout's spacing dy: from the lowest y up, a run starts where
    MIN_FRINGES maxima fit with the edge behind them and inside the lineout, and grows while the
    next maximum still fits. Returns [{"edge_um", "order0", "first_um", "last_um", "fringes",
    "misfit_um", "continues"}] ascending; "continues" is True where a run begins at the maximum
    right after the previous run's last (the same fringes, past an order the law lost)."""
    y = np.asarray(y_um, float)
    dy = y[1] - y[0]
    m = intensity_maxima_um(y, I)
    runs, i, end = [], 0, -2
    while i + MIN_FRINGES <= len(m):
        j = i + MIN_FRINGES
        fit = fit_chirp(m[i:j], lambda_z_um2)
        if not (fit[2] < dy and y[0] < fit[0] < m[i]):
            i += 1
            continue
        while j < len(m):
            longer = fit_chirp(m[i:j + 1], lambda_z_um2)
            if not (longer[2] < dy and y[0] < longer[0] < m[i]):
                break
            fit, j = longer, j + 1
        runs.append({"edge_um": float(fit[0]), "order0": float(fit[1]), "first_um": float(m[i]),
                     "last_um": float(m[j - 1]), "fringes": j - i, "misfit_um": float(fit[2]), "continues": i == end + 1})
        i, end = j, j - 1
    return runs


#: a chirp is an edge's own when it starts within this many orders of the edge: the caustic of a
#: front 0.2-2.5 um wide of 12-40 rad takes its first one or two (the synthetic fronts of
#: tests/test_pci_fronts.py start at orders 0.9-2.1, the paper-resolution runs' at 0.8-0.9); the
#: weak far fringes of fronts 6-10 um wide start at orders 7-41 (the D = 1 um runs), where the
#: chirp's spacing changes too slowly to tell one edge from another (docs/pci.md)
MAX_FIRST_ORDER = 3.0


def _apply_fringes(fronts: list[dict], chirps: list[dict], reach_um: float) -> list[dict]:
    """The displacement rule's fronts with the fringe rule applied (find_fronts): a chirp that
    starts near its edge (order0 < MAX_FIRST_ORDER) is an edge, a front ``"rule": "fringes"``
    at its edge, and the displacement peaks on its fringes (detector y from the edge to its last
    fringe, continuations included) or with their source within reach_um of its edge (the dark
    side of its caustic) are not fronts. A chirp that starts at a higher order says nothing
    about fronts."""
    out = list(fronts)
    k = 0
    while k < len(chirps):
        c, last = chirps[k], chirps[k]["last_um"]
        while k + 1 < len(chirps) and chirps[k + 1]["continues"]:
            k += 1
            last = chirps[k]["last_um"]
        k += 1
        if c["order0"] < MAX_FIRST_ORDER:
            y_e = c["edge_um"]
            out = [f for f in out if not (f["rule"] == "displacement" and (
                y_e < f["detector_y_um"] <= last or abs(f["y_um"] - y_e) <= reach_um))]
            out.append({"y_um": y_e, "detector_y_um": y_e, "displacement_um": 0.0, "rule": "fringes",
                        "fringes": c["fringes"], "order0": c["order0"], "misfit_um": c["misfit_um"]})
    return sorted(out, key=lambda f: -f["y_um"])


def front_rule_text(rule: str) -> str:
    """The words a fronts file gives for find_fronts's rule."""
    ramp = "then finite-width fronts by their fitted forward model (rule ramp), " if rule == "ramp" else ""
    return (f"pci.find_fronts: sharp fronts by their Fresnel pattern (rule edge), {ramp}others at the source of the "
            "light's displacement peaks (rule displacement), but where the fringes ahead of a front follow one edge's "
            "chirp: there the front at that edge (rule fringes) (docs/pci.md)")


def find_fronts(y_um, I, sqrt_lambda_z_um: float, min_prominence_um: float = MIN_PROMINENCE_UM,
                detector_fwhm_um: float = DETECTOR_FWHM_UM, rule: str = "pattern",
                beta_over_delta: float | None = None) -> list[dict]:
    """Fronts in a lineout along y (the shock moving toward +y), from the undisturbed side back,
    by three rules (docs/pci.md):

    - sharp fronts (find_sharp_fronts): fronts much narrower than sqrt(lambda z), found by their
      Fresnel pattern, at the edge (``"rule": "edge"``);
    - with rule "ramp", where there is none: fronts of finite width (find_ramp_fronts, the
      forward model of a few fronts fitted together; beta_over_delta the material's, default
      carbon at 7 keV), when the fit leaves less than MAX_RAMP_RESIDUAL of the variance
      (``"rule": "ramp"``, at the middle of each front's phase step; 6-25 s for a 60 um lineout);
    - else refraction: each peak of the displacement E(Y) (displacement_um, level from the last
      4 sqrt(lambda z)) that stands min_prominence_um above its surroundings is a front at its
      source y0 = Y - E(Y), the steepest point of the projected density (``"rule":
      "displacement"``), unless it lies within the fit window (EDGE_HALF_WINDOW sqrt(lambda z))
      of a sharp front; E is taken from the lineout divided by the sharp fronts' fitted patterns
      (their fringes of 3-30 rad made such peaks 4-9 um from the edge);
    - and fringes (fringe_chirps, _apply_fringes): a front narrow enough to diffract but too wide
      for the edge fit throws a chirp of fringes ahead of it, whose crossings of the level are
      displacement peaks and not fronts; a run of maxima on one edge's chirp from near its
      first order is a front at that edge (``"rule": "fringes"``) and takes the displacement peaks on
      it out.

    The first is the elastic front, the next the plastic one. Each rule's offset from the true
    front is measured (docs/pci.md). Returns [{"y_um", "detector_y_um", "displacement_um",
    "rule", ...}], largest y first; an edge's detector_y_um is its y (no displacement)."""
    y, I = np.asarray(y_um, float), np.asarray(I, float)
    if rule not in FRONT_RULES:
        raise ValueError(f"rule={rule!r} is not allowed; choose one of {', '.join(FRONT_RULES)}")
    sharp = find_sharp_fronts(y, I, sqrt_lambda_z_um, detector_fwhm_um)
    if rule == "ramp" and not sharp:
        ramp, residual = find_ramp_fronts(y, I, sqrt_lambda_z_um, detector_fwhm_um, beta_over_delta)
        if ramp and residual < MAX_RAMP_RESIDUAL:
            return [{**f, "detector_y_um": f["y_um"], "displacement_um": 0.0, "residual": residual} for f in ramp]
    I_fronts = I / np.prod([f["pattern"] for f in sharp], axis=0)  # the lineout less the sharp fronts' patterns
    E = displacement_um(y, I_fronts, 4.0 * sqrt_lambda_z_um)
    reach = EDGE_HALF_WINDOW * sqrt_lambda_z_um
    fronts = [{"y_um": f["y_um"], "detector_y_um": f["y_um"], "displacement_um": 0.0, "rule": "edge",
               **{k: v for k, v in f.items() if k != "pattern"}} for f in sharp]
    for i in _peaks(E, min_prominence_um):
        y0 = float(y[i] - E[i])
        if all(abs(y0 - f["y_um"]) > reach and abs(y[i] - f["y_um"]) > reach for f in sharp):
            fronts.append({"y_um": y0, "detector_y_um": float(y[i]), "displacement_um": float(E[i]),
                           "rule": "displacement"})
    chirps = [c for c in fringe_chirps(y, I_fronts, sqrt_lambda_z_um ** 2)
              if all(abs(c["edge_um"] - f["y_um"]) > reach for f in sharp)]
    return _apply_fringes(fronts, chirps, reach)


# ------------------------------------------------------------------------------ detector files

#: detector counts of intensity 1 (the flat field) in the 16-bit images written here
COUNTS_PER_UNIT = 16384


def write_detector_png(path, relative, pixel_um: float) -> None:
    """A 16-bit greyscale PNG of a flat-field-relative image (y, x), as a detector shows it: rows
    from the largest y (top) down, COUNTS_PER_UNIT counts per unit of the flat field (clipped at
    65535), its pixel size in the PNG's pHYs chunk (pixels per metre). Written atomically."""
    from PIL import Image as PILImage

    from tishock import io

    counts = np.clip(np.rint(np.asarray(relative)[::-1] * COUNTS_PER_UNIT), 0, 65535).astype(np.uint16)
    dpi = 25400.0 / pixel_um
    with io.atomic_path(path) as tmp:
        PILImage.fromarray(counts).save(tmp, format="PNG", dpi=(dpi, dpi))


def read_detector_image(path, pixel_um: float | None = None) -> tuple[np.ndarray, float]:
    """(image (y, x) as floats with row 0 the smallest y, pixel size um) of a detector image: a
    16-bit (or 8-bit, or float) greyscale PNG or TIFF, turned so that the shock runs up the picture.
    The pixel size (at the sample) is `pixel_um`, or else the file's resolution (PNG pHYs, TIFF
    X/YResolution). Flat-field correct it (divide by an image without the sample) before taking
    fronts, as find_fronts expects."""
    from PIL import Image as PILImage

    with PILImage.open(path) as im:
        if im.mode not in ("I;16", "I;16B", "I", "F", "L"):
            raise ValueError(f"{path}: image mode {im.mode!r} is not allowed; give a greyscale image "
                             "(8- or 16-bit integer, or float)")
        dpi = im.info.get("dpi")
        image = np.asarray(im, dtype=np.float64)[::-1]
    if pixel_um is None:
        if not dpi or not dpi[0] > 1.0:
            raise ValueError(f"{path}: the file gives no pixel size; pass pixel_um")
        pixel_um = 25400.0 / float(dpi[0])
    return image, float(pixel_um)


def flat_field_corrected(image, flat, dark=None, names=("image", "flat", "dark")) -> np.ndarray:
    """(image - dark) / (flat - dark): a detector image relative to its flat field (the beam with
    no sample), as the synthetic images are, with the dark frame (no beam) taken off both; dark
    None: zero. Refused where the shapes differ or the flat field is not brighter than the dark
    frame (a division by nothing)."""
    image, flat = np.asarray(image, float), np.asarray(flat, float)
    dark = np.zeros_like(image) if dark is None else np.asarray(dark, float)
    for name, other in ((names[1], flat), (names[2], dark)):
        if other.shape != image.shape:
            raise ValueError(f"{name} is {other.shape[1]} x {other.shape[0]} pixels, the {names[0]} "
                             f"{image.shape[1]} x {image.shape[0]}; they must be the same size")
    signal = flat - dark
    bad = int(np.count_nonzero(~(signal > 0)))
    if bad:
        raise ValueError(f"{names[1]}: {bad} pixels are not brighter than the {names[2]} frame; the flat field must "
                         "be the beam with no sample")
    return (image - dark) / signal


def square_pixels(image, dx_um: float, dy_um: float) -> np.ndarray:
    """The image (y, x) on square pixels of side dx: rows averaged in blocks of dx/dy (an
    integer), as a detector pixel integrates the intensity."""
    m = int(round(dx_um / dy_um))
    n = (np.shape(image)[0] // m) * m
    return np.asarray(image)[:n].reshape(n // m, m, -1).mean(axis=1)
