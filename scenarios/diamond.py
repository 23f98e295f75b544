"""The paper's diamond scenes: the 1D column and the 2D slab, driven by the ablator model.

- 1D column: 200 um of diamond (D = 0.05 um by default), a 10-row piston layer at its face moving
  with v_P(t, I0) (PHYSICS.md section 5).
- 2D slab: 630 um along x (periodic) by 240 um along y, D = 0.25 um by default, the piston rows at
  y < 0 moving with v_P(t, I(x)) across the super-Gaussian spot centred on the slab (x = W/2).

The round spot (``geometry = "rz"``, 2D): the half slab's lattice as rings about the spot axis,
r = 0..W/2 (x = r, the axis the symmetry plane r = 0, a frictionless rigid wall at r = W/2), the
drive v_P(t, I(r)) (tishock.kernels.sph; docs/rz.md).

v_P(t, I) comes from a profile table (default: tishock's own, tishock/data/ablator_profiles.csv,
made by `tishock ablator generate`; or any MULTI/HYADES/HELIOS table in the documented format),
interpolated by the arrival-aligned method unless told otherwise. Times count from the start
of the laser pulse. Defaults are the paper's values.

Tension: the artificial stress (eps = 0.1, tishock.kernels.tension) against the SPH tensile
instability, on by default; spall at the material's spall strength (diamond 16.5 GPa), off by
default (``spall``): under the largest-principal-stress criterion released diamond that is still
compressed fails in the 2D slab (``spall_criterion``; docs/tension.md).

Numerics: the pair-average continuity and work (tishock.kernels.sph), CFL 0.3, h = 1.2 D. Work
the scene does not need is left out: the 2D slab is simulated as its half x in [0, W/2] between two symmetry planes
(``half_slab``; the spot is symmetric about its centre and, by periodicity, about x = 0), the
sample is cut at the depth no wave reaches by ``t_end_ns`` (``trim``), and particles the waves
have not reached are not computed (tishock.simulation.SolverOptions.skip_at_rest).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import typing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tishock import ablator, io
from tishock import materials as mat_lib
from tishock.checks import check_keys, is_number
from tishock.materials import Material, Strength
from tishock.particles import ParticleSet
from tishock.kernels.sph import GEOMETRIES
from tishock.simulation import PistonDrive, SceneInfo, Simulation, SolverOptions

#: the diamond scenes' solver options: the solver's defaults (tishock.simulation.SolverOptions)
#: but for the artificial stress against the tensile instability, on (eps = 0.1), and the driven
#: face, which slides under the ablator plasma ("slip")
SOLVER = SolverOptions(artificial_stress=0.1, piston_contact="slip")

SAMPLE_NS = 0.1  # the fronts are sampled every 0.1 ns (SceneInfo.sample_ns); output times lie on that grid
DRIVE_SAMPLE_NS = 0.01


#: the value types of the scene's fields: what each accepts and how an error says it
_ACCEPTS = {
    int: (lambda v: isinstance(v, numbers.Integral) and not isinstance(v, bool), "a whole number"),
    float: (is_number, "a number"),
    bool: (lambda v: isinstance(v, bool), "true or false"),
    str: (lambda v: isinstance(v, str), "a string"),
    tuple: (lambda v: isinstance(v, (tuple, list)) and all(map(is_number, v)), "a list of numbers"),
    dict: (lambda v: isinstance(v, dict), "a table (a [scene.material] section in a scene file)"),
}


@functools.cache
def field_types() -> dict[str, tuple[type, bool]]:
    """Each DiamondScene field -> (its value type, whether it may be None)."""
    types = {}
    for name, hint in typing.get_type_hints(DiamondScene).items():
        args = typing.get_args(hint) or (hint,)
        types[name] = (next(t for t in args if t is not type(None)), type(None) in args)
    return types


@dataclass(frozen=True)
class DiamondScene:
    """The validated options of a diamond scene (units in the names)."""

    dim: int = 1
    intensity_W_cm2: float = 6e12
    D_um: float | None = None  # default 0.05 (1D), 0.25 (2D)
    t_end_ns: float = 12.0
    Y_GPa: float = 70.0
    poisson: float = 0.15
    G_GPa: float | None = None  # a constant shear modulus instead of the constant Poisson ratio
    eos: str = "linear_usup"
    length_um: float = 200.0  # 1D column (the paper's 200 um)
    width_um: float = 630.0  # 2D slab along x
    depth_um: float = 240.0  # 2D slab along y
    R0_um: float = 125.0  # spot radius of I(x) = I0 exp(-(x^2/(2 R0^2))^3)
    profiles: str | None = None  # profile table path; None: tishock's own
    interpolation: str = "arrival"
    extrapolate: bool = False
    output_times_ns: tuple = field(default=(3.0, 5.0, 8.0, 10.0, 12.0))
    gauges_um: tuple = field(default=(25.0, 50.0, 100.0, 150.0))  # fixed gauges on the spot axis (y, um)
    lagrangian_gauges_um: tuple = field(default=(25.0, 50.0, 100.0, 150.0))  # particles starting at these y
    # the solver's options (tishock.simulation.SolverOptions; defaults: SOLVER)
    cfl: float = SOLVER.cfl
    h_factor: float = SOLVER.h_factor  # smoothing length h = h_factor D (kernel support 2h)
    continuity: str = SOLVER.continuity  # the velocity of the volume change and work (tishock.kernels.sph)
    artificial_stress: float = SOLVER.artificial_stress  # eps of the artificial stress (0: off)
    integrator: str = SOLVER.integrator  # "midpoint" (one rates evaluation per step) or "heun" (two)
    reconstruction: str = SOLVER.reconstruction  # the contact states: the particles' own ("first") or
    # extrapolated ("second")
    piston_contact: str = SOLVER.piston_contact  # 2D: the driven face slides ("slip") or is held ("stick")
    skip_at_rest: bool = SOLVER.skip_at_rest  # no rates for the particles no wave has reached
    shock_impedance: bool = SOLVER.shock_impedance  # the two-shock impedance in sample contacts (tishock.kernels.sph)
    spall: bool = False  # the sample fails where its largest principal tension exceeds spall_GPa (docs/tension.md;
    # under spall_criterion "principal_tensile_mean" only where its mean stress is tensile too)
    spall_GPa: float | None = None  # default: the material's (diamond 16.5 GPa, Abrosimov et al. 2014)
    spall_criterion: str | None = None  # tishock.materials.SPALL_CRITERIA; default: the material's ("principal")
    n_piston_rows: int = 10
    half_slab: bool = True  # 2D: simulate x in [0, W/2] between two symmetry planes (the spot is symmetric)
    geometry: str = "planar"  # 2D: "planar" (the paper's slab, plane strain) or "rz" (the round spot: x = r from
    # the spot axis, the half slab's r = 0..W/2 as rings, a frictionless wall at r = W/2)
    trim: bool = True  # leave out the part of the sample no wave can reach by t_end_ns
    material: dict | None = None  # a user material (tishock.materials.from_dict) instead of diamond

    def __hash__(self):  # the material table is a dict; scenes are compared by value
        return hash(repr(self))

    def __post_init__(self):
        """Check every field (errors name it, its value and what is allowed), then complete the
        scene: the defaults that depend on other fields are resolved and stored in the fields
        themselves (the one place a frozen scene is written), so that the scene, and the
        scene.toml written from it, say exactly what runs."""
        self._check_fields()
        for name, value in self._resolved().items():
            object.__setattr__(self, name, value)
        self.solver_options()  # validates the CFL number, h_factor, continuity, artificial stress, integrator,
        # reconstruction
        if self.material is not None:
            self.build_material()  # validates the user's material before any particle is built

    def _bad(self, name: str, allowed: str, value=None):
        raise ValueError(f"{name}={getattr(self, name) if value is None else value!r} is not allowed; "
                         f"it must be {allowed}")

    def _check_fields(self) -> None:
        """Each field's type, and the range of those that stand alone."""
        for name, (kind, optional) in field_types().items():
            accepts, allowed = _ACCEPTS[kind]
            value = getattr(self, name)
            if not (accepts(value) or (optional and value is None)):
                self._bad(name, allowed)
        if self.dim not in (1, 2):
            self._bad("dim", "1 or 2")
        for name in ("intensity_W_cm2", "t_end_ns", "length_um", "width_um", "depth_um", "R0_um"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                self._bad(name, "a finite number > 0")
        if not (math.isfinite(self.Y_GPa) and self.Y_GPa >= 0):
            self._bad("Y_GPa", "a finite number >= 0")
        if not (-1.0 < self.poisson < 0.5):
            self._bad("poisson", "in (-1, 0.5)")
        if self.G_GPa is not None and not (math.isfinite(self.G_GPa) and self.G_GPa > 0):
            self._bad("G_GPa", "a finite number > 0 (or unset, for the constant Poisson ratio)")
        if self.eos not in mat_lib.DIAMOND_EOS:
            self._bad("eos", f"one of {', '.join(mat_lib.DIAMOND_EOS)}")
        if self.interpolation not in ablator.METHODS:
            self._bad("interpolation", f"one of {', '.join(ablator.METHODS)}")
        if self.n_piston_rows < 3:
            self._bad("n_piston_rows", ">= 3")
        if self.spall_GPa is not None and not (math.isfinite(self.spall_GPa) and self.spall_GPa > 0):
            self._bad("spall_GPa", "a finite number > 0 (GPa), or unset for the material's own")
        if self.geometry not in GEOMETRIES:
            self._bad("geometry", f"one of {', '.join(GEOMETRIES)}")
        if self.geometry == "rz" and (self.dim != 2 or not self.half_slab):
            self._bad("geometry", "'planar' unless dim = 2 and half_slab = true (the rz target is the half slab's "
                      "r = 0..W/2 about the spot axis)")
        if self.spall_criterion is not None and self.spall_criterion not in mat_lib.SPALL_CRITERIA:
            self._bad("spall_criterion", f"one of {', '.join(mat_lib.SPALL_CRITERIA)}, or unset for the material's own")

    def _resolved(self) -> dict:
        """The fields that depend on others, resolved and checked: D_um (default by dim, at most
        1/20 of the sample), the output times inside the run (on the front sampling grid), the
        gauges inside the sample, the profile table's absolute path."""
        out = {}
        D = self.D_um if self.D_um is not None else (0.05 if self.dim == 1 else 0.25)
        size = self.length_um if self.dim == 1 else min(self.width_um, self.depth_um)
        if not (math.isfinite(D) and 0 < D <= size / 20):
            self._bad("D_um", f"> 0 and at most 1/20 of the sample ({size / 20:g} um)", D)
        out["D_um"] = D
        unsampled = [t for t in self.output_times_ns if not (math.isfinite(t) and t > 0)]
        if unsampled:
            raise ValueError(f"output_times_ns={unsampled} are not allowed; output times must be > 0 and finite")
        times = tuple(float(t) for t in self.output_times_ns if t <= self.t_end_ns + 1e-9)
        late = [t for t in self.output_times_ns if t > self.t_end_ns + 1e-9]
        if late and tuple(self.output_times_ns) != DiamondScene.__dataclass_fields__["output_times_ns"].default:
            raise ValueError(f"output_times_ns={late} lie past t_end_ns={self.t_end_ns}; "
                             "output times must be <= the end time")
        off_grid = [t for t in times if abs(t / SAMPLE_NS - round(t / SAMPLE_NS)) > 1e-6]
        if off_grid:
            raise ValueError(f"output_times_ns={off_grid} are not multiples of the {SAMPLE_NS} ns sampling of the fronts")
        out["output_times_ns"] = times
        if self.profiles is not None:
            out["profiles"] = str(Path(self.profiles).resolve())
        extent = self.length_um if self.dim == 1 else self.depth_um
        for name in ("gauges_um", "lagrangian_gauges_um"):
            kept = tuple(float(y) for y in getattr(self, name) if 0 <= y <= extent)
            if len(kept) != len(getattr(self, name)) and getattr(self, name) != DiamondScene.__dataclass_fields__[name].default:
                raise ValueError(f"{name}={getattr(self, name)} has positions outside the sample [0, {extent:g}] um")
            out[name] = kept
        return out

    @staticmethod
    def from_toml(path) -> "DiamondScene":
        """A scene from the [scene] table of a TOML file; errors name the file, and unknown keys
        are refused with the nearest valid name."""
        opts = io.read_scene_table(path)
        check_keys(f"{path}: [scene]", opts, [f.name for f in dataclasses.fields(DiamondScene)])
        for key in ("output_times_ns", "gauges_um", "lagrangian_gauges_um"):
            if isinstance(opts.get(key), list):
                opts[key] = tuple(opts[key])
        try:
            return DiamondScene(**opts)
        except ValueError as err:
            raise ValueError(f"{path}: {err}") from None

    def build_material(self) -> Material:
        """The sample's material: diamond with the scene's EoS and strength, or the user's; its
        spall strength and criterion the scene's ``spall_GPa`` and ``spall_criterion`` (default the
        material's own), none without ``spall``."""
        if self.material is not None:
            mat = mat_lib.from_dict(self.material, "scene.material")
        else:
            base = mat_lib.get(mat_lib.DIAMOND_EOS[self.eos])
            if self.Y_GPa == 0:
                mat = base.with_strength(None)
            else:
                st = Strength(Y_GPa=self.Y_GPa, G_GPa=self.G_GPa) if self.G_GPa else Strength(Y_GPa=self.Y_GPa,
                                                                                               poisson=self.poisson)
                mat = base.with_strength(st)
        if not self.spall:
            return mat.with_spall(None)
        if self.spall_criterion is not None:
            mat = dataclasses.replace(mat, spall_criterion=self.spall_criterion)
        return mat if self.spall_GPa is None else mat.with_spall(self.spall_GPa)

    def solver_options(self) -> SolverOptions:
        """The scene's solver options (every SolverOptions field is a scene field of that name)."""
        return SolverOptions(**{f.name: getattr(self, f.name) for f in dataclasses.fields(SolverOptions)})

    def profile_table(self) -> ablator.ProfileTable:
        return io.load_profiles(self.profiles or ablator.SHIPPED_TABLE)

    def check_intensity(self, table: ablator.ProfileTable) -> None:
        """Refuse a peak intensity outside the table's range unless ``extrapolate`` is set (below
        it v_P scales linearly in I, above it with the Lindl pressure: tishock.ablator)."""
        lo, hi = table.I_range_W_cm2
        side = "below" if self.intensity_W_cm2 < lo else "above" if self.intensity_W_cm2 > hi else None
        if side and not self.extrapolate:
            raise ValueError(f"intensity_W_cm2={self.intensity_W_cm2:g} is {side} the profile table's range "
                             f"[{lo:g}, {hi:g}] W/cm^2 ({table.source}); pass extrapolate=True to extrapolate")


#: the reach of the waves (see :func:`reach_um`) is taken this much faster than the fastest wave
REACH_SAFETY = 1.1


def reach_um(scene: DiamondScene, mat: Material, drive: PistonDrive) -> float:
    """How far into the sample any wave can get by t_end_ns: REACH_SAFETY times the faster of the
    elastic precursor (the HEL state's wave speed) and the hydrodynamic shock driven by the peak
    piston velocity (every wave in between is slower than one of them), times t_end_ns, plus
    four kernel supports. Beyond it the sample stays at rest and is left out (``trim``). A material
    that never yields (no HEL) has elastic shocks faster than both: nothing is left out."""
    from tishock import exact

    u_peak = float(np.max(drive.values))
    V = exact.piston_shock(mat.eos, max(u_peak, 1e-3)).Us_kms
    if mat.has_strength:
        hel = exact.yielding_hel_state(mat)
        if hel is None:
            return math.inf
        V = max(V, hel.V_kms)
    return REACH_SAFETY * V * scene.t_end_ns + 4 * 2 * scene.h_factor * scene.D_um


def _drive(scene: DiamondScene, table, I_columns) -> PistonDrive:
    t = np.arange(0.0, scene.t_end_ns + 2 * DRIVE_SAMPLE_NS, DRIVE_SAMPLE_NS)
    v = ablator.interface_velocity_kms(table, t[None, :], np.asarray(I_columns)[:, None],
                                       scene.interpolation, scene.extrapolate)
    return PistonDrive(values=v, t0_ns=0.0, dt_ns=DRIVE_SAMPLE_NS)


def drive_starts_ns(scene: DiamondScene, table) -> float | None:
    """When the ablator's shock first moves the sample's face at the peak intensity (the drive's
    first sample above 1e-3 km/s, searched over the table's whole time range)."""
    t = np.arange(0.0, table.t_span_ns[1], DRIVE_SAMPLE_NS)
    v = ablator.interface_velocity_kms(table, t[None, :], np.array([[scene.intensity_W_cm2]]),
                                       scene.interpolation, scene.extrapolate)
    return PistonDrive(values=v, t0_ns=0.0, dt_ns=DRIVE_SAMPLE_NS).first_motion_ns()


def scene_info(scene: DiamondScene, table, spot_x_um: float | None, rear_face_um: float | None) -> SceneInfo:
    """What the runner needs of a diamond scene."""
    return SceneInfo(t_end_ns=scene.t_end_ns, output_times_ns=scene.output_times_ns, sample_ns=SAMPLE_NS,
                     D_um=scene.D_um, axis_length_um=scene.length_um if scene.dim == 1 else scene.depth_um,
                     sample_material=0,
                     spot_x_um=spot_x_um, gauges_um=scene.gauges_um, lagrangian_gauges_um=scene.lagrangian_gauges_um,
                     intensity_W_cm2=scene.intensity_W_cm2, drive_starts_ns=drive_starts_ns(scene, table),
                     rear_face_um=rear_face_um, geometry=scene.geometry, options=scene)


def setup_file(path) -> Simulation:
    """A ready diamond simulation from a scene file (a run folder's scene.toml)."""
    return setup(DiamondScene.from_toml(path))


def setup(scene: DiamondScene | None = None, **options) -> Simulation:
    """A ready diamond simulation: setup(DiamondScene(...)) or setup(dim=2, intensity_W_cm2=7e12, ...)."""
    scene = scene or DiamondScene(**options)
    table = scene.profile_table()
    scene.check_intensity(table)
    mat = scene.build_material()
    D, rows = scene.D_um, scene.n_piston_rows
    rho0, e0 = mat.rho0, mat.eos.e_ref
    opts = scene.solver_options()
    if scene.dim == 1:  # the drive first: a bad profile query fails before any particle exists
        drive = _drive(scene, table, [scene.intensity_W_cm2])
        length = min(scene.length_um, reach_um(scene, mat, drive)) if scene.trim else scene.length_um
        n_len = max(int(round(length / D)), 1)
        sample = ParticleSet.lattice(1, [0.0], [n_len], D, rho0, e0)
        piston = ParticleSet.lattice(1, [-rows * D], [rows], D, rho0, e0, drive=0)
        rear = n_len * D if length >= scene.length_um else None
        sim = Simulation(ParticleSet.concat(piston, sample), [mat], drive, opts, name="diamond_1d",
                         scene=scene_info(scene, table, None, rear))
    else:
        rz = scene.geometry == "rz"
        if rz:  # r in [0, W/2]: the spot centre is the axis r = 0
            nx = int(round(0.5 * scene.width_um / D))
            centre = 0.0
        elif scene.half_slab:  # x in [0, W/2]: the spot centre is the symmetry plane x = W/2
            nx = int(round(0.5 * scene.width_um / D))
            centre = nx * D
        else:
            nx = int(round(scene.width_um / D))
            centre = 0.5 * nx * D
        x_cols = (np.arange(nx) + 0.5) * D
        drive = _drive(scene, table, ablator.spot_intensity(x_cols, scene.intensity_W_cm2, scene.R0_um, centre))
        depth = min(scene.depth_um, reach_um(scene, mat, drive)) if scene.trim else scene.depth_um
        ny = max(int(round(depth / D)), 1)
        # the face particle of each column (the sample follows the piston layer, x-major): what a
        # sliding face carries the column along with (piston_contact "slip")
        drive = dataclasses.replace(drive, probe=tuple(nx * rows + np.arange(nx) * ny))
        rear = ny * D if depth >= scene.depth_um else None
        sample = ParticleSet.lattice(2, [0.0, 0.0], [nx, ny], D, rho0, e0)
        piston = ParticleSet.lattice(2, [0.0, -rows * D], [nx, rows], D, rho0, e0, drive="column")
        particles = ParticleSet.concat(piston, sample)
        boundary = dict(mirror_x_um=(0.0, nx * D)) if scene.half_slab else dict(periodic_x_um=nx * D)
        sim = Simulation(particles.as_rings() if rz else particles, [mat], drive, opts, name="diamond_2d",
                         scene=scene_info(scene, table, centre, rear), geometry=scene.geometry, **boundary)
    return sim
