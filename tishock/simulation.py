"""The simulation: particles and materials in, the Taichi state and the time loop inside.

Data flow: a scene builds a :class:`~tishock.particles.ParticleSet`, a list of
:class:`~tishock.materials.Material` and a :class:`PistonDrive`; :class:`Simulation` owns the
Taichi fields built from them and advances them; writers and diagnostics read
:meth:`Simulation.fields`.
"""

from __future__ import annotations

import math
import time
import weakref
from dataclasses import dataclass, field

import numpy as np

from tishock import runtime
from tishock.checks import check_choice
from tishock.kernels import grid as grid_mod
from tishock.kernels import pool, sph
from tishock.materials import Material, Strength
from tishock.particles import ParticleSet


#: the loop guard stops a run whose CFL time step falls below this fraction of its first one
DT_FLOOR_FRACTION = 1e-4


class SimulationError(RuntimeError):
    """A run stopped because its state became unphysical or its grid could not hold it."""


@dataclass(frozen=True)
class SolverOptions:
    """Numerical choices: h = h_factor D (cubic spline, support 2h), dt = cfl min h/c."""

    h_factor: float = 1.2
    cfl: float = 0.3
    continuity: str = "average"  # "average" or "contact": the velocity in theta_dot and L
    skip_at_rest: bool = True  # no rates for particles the first wave has not reached (to 1e-12)
    artificial_stress: float = 0.0  # eps of the artificial stress against the tensile instability (0: none)
    integrator: str = "midpoint"  # "midpoint" (one rates evaluation per step) or "heun" (two)
    reconstruction: str = "first"  # the contact states: the particles' own ("first") or extrapolated ("second")
    piston_contact: str = "stick"  # 2D: the piston holds the face ("stick") or lets it slide ("slip")
    shock_impedance: bool = False  # sample contacts: the two-shock impedance rho (c_l + s u_close/2), not rho c_l

    #: the largest CFL number accepted by each integrator: the measured stability limits (docs/
    #: extremes.md: Heun ~0.9 in 2D, ~1.0 in 1D; midpoint ~0.42 in 2D, ~0.52 in 1D) over 1.4-1.5
    CFL_MAX = {"heun": 0.6, "midpoint": 0.3}

    def __post_init__(self):
        if self.integrator not in self.CFL_MAX:
            raise ValueError(f"integrator={self.integrator!r} is not allowed; choose {' or '.join(map(repr, self.CFL_MAX))}")
        if not (0.0 < self.cfl <= self.CFL_MAX[self.integrator]):
            raise ValueError(f"cfl={self.cfl!r} is not allowed with integrator={self.integrator!r}; it must lie in "
                             f"(0, {self.CFL_MAX[self.integrator]}]")
        if self.continuity not in ("average", "contact"):
            raise ValueError(f"continuity={self.continuity!r} is not allowed; choose 'average' or 'contact'")
        if not (0.8 <= self.h_factor <= 2.5):
            raise ValueError(f"h_factor={self.h_factor!r} is not allowed; it must lie in [0.8, 2.5]")
        if not (0.0 <= self.artificial_stress <= 1.0):
            raise ValueError(f"artificial_stress={self.artificial_stress!r} is not allowed; it must lie in [0, 1]")
        check_choice("reconstruction", self.reconstruction, sph.RECONSTRUCTIONS)
        check_choice("piston_contact", self.piston_contact, sph.PISTON_CONTACTS)

    def kernel_switches(self, dim: int, materials: list[Material], drive_mode: str, periodic: bool, mirror: bool,
                        geometry: str = "planar", lateral_drive: bool = False):
        """The kernels' compile-time choices for these options and a scene's dimension, materials,
        drive (its mode, and whether it pushes along x: PistonDrive.lateral), boundaries and
        geometry (tishock.kernels.sph.KernelSwitches; contact groups, open interfaces, are
        values)."""
        return sph.KernelSwitches(dim=dim, eos_kinds=tuple(sorted({m.eos.kind for m in materials})),
                                  strength=any(m.has_strength for m in materials), continuity=self.continuity,
                                  drive_mode=drive_mode, artificial_stress=self.artificial_stress > 0,
                                  spall=any(m.spall_GPa is not None for m in materials),
                                  reconstruction=self.reconstruction, piston_contact=self.piston_contact,
                                  periodic=periodic, mirror=mirror, geometry=geometry,
                                  shock_impedance=self.shock_impedance, drive_axis=0 if lateral_drive else dim - 1)


@dataclass(frozen=True)
class PistonDrive:
    """What the piston layer does, per column, sampled every dt_ns from t0_ns.

    mode "velocity": ``values`` are piston velocities (km/s along the shock axis).
    mode "pressure": ``values`` are pressures (GPa) the piston applies to the face it drives;
    ``probe`` names, per column, the particle (index in the scene's ParticleSet) at that face.
    A pressure drive needs it, and so does a 2D velocity drive with ``piston_contact`` "slip"
    (the column moves across the axis with it).

    ``lateral`` (2D): the piston pushes along x instead of the shock axis, its columns rows of
    one y each; in rz that is a radial face, the bore of a thick-walled cylinder under internal
    pressure (Lame's problem, tests/test_rz.py).
    """

    values: np.ndarray  # (n_columns, n_times)
    t0_ns: float = 0.0
    dt_ns: float = 1.0
    mode: str = "velocity"
    probe: tuple | None = None
    lateral: bool = False

    @staticmethod
    def constant(v_kms: float, n_columns: int = 1) -> "PistonDrive":
        return PistonDrive(values=np.full((n_columns, 2), float(v_kms)))

    def __post_init__(self):
        v = np.atleast_2d(np.asarray(self.values, dtype=np.float64))
        if not np.all(np.isfinite(v)):
            raise ValueError("PistonDrive.values has values that are not finite")
        if not self.dt_ns > 0:
            raise ValueError(f"PistonDrive.dt_ns={self.dt_ns!r} is not allowed; it must be > 0")
        if self.mode not in ("velocity", "pressure"):
            raise ValueError(f"PistonDrive.mode={self.mode!r} is not allowed; choose 'velocity' or 'pressure'")
        if self.mode == "pressure" and (self.probe is None or len(self.probe) != v.shape[0]):
            raise ValueError(f"PistonDrive: a pressure drive needs one probe particle per column ({v.shape[0]}); "
                             f"got probe={self.probe!r}")
        object.__setattr__(self, "values", v)

    def first_motion_ns(self, threshold: float = 1e-3) -> float | None:
        """The first sample time at which a column's drive exceeds ``threshold`` (km/s for a
        velocity drive, GPa for a pressure drive); None if it never does."""
        moving = np.flatnonzero(np.any(np.abs(self.values) > threshold, axis=0))
        return None if len(moving) == 0 else float(self.t0_ns + moving[0] * self.dt_ns)


@dataclass(frozen=True)
class SceneInfo:
    """What a scene declares for the runner (tishock.run), carried by its :class:`Simulation`.

    The runner reads this and nothing of the scene's module: the end time, the output times
    (frames and wave states), the sampling of the fronts, the particle size, the shock axis's
    extent, the material its diagnostics read (the wave table, the fronts, the free surface, the
    spall and the HEL are those of the particles of ``sample_material``, an index into the
    simulation's materials), where the spot axis is, the gauges, and the scene's own description (``options``: a
    dataclass of plain values, written as the run's scene.toml, from which the scene can be set up
    again).
    """

    t_end_ns: float
    output_times_ns: tuple[float, ...]
    sample_ns: float  # the fronts are sampled every sample_ns; the output times lie on that grid
    D_um: float
    axis_length_um: float  # the sample's extent along the shock axis (the x-t diagram's range)
    sample_material: int  # the material (index) the diagnostics read
    spot_x_um: float | None = None  # 2D: x of the spot axis (the half slab's symmetry plane); None in 1D
    gauges_um: tuple[float, ...] = ()  # fixed gauges on the spot axis (y, um)
    lagrangian_gauges_um: tuple[float, ...] = ()  # gauges riding the particles that start at these y
    intensity_W_cm2: float | None = None
    drive_starts_ns: float | None = None  # when the drive first moves the sample's face
    geometry: str = "planar"  # 2D: "planar" or "rz" (x = r; the Simulation's own)
    rear_face_um: float | None = None  # the sample's rear free surface (axis position at t = 0); None
    # where the sample was cut short of it (trimmed: no wave reaches it by the end time)
    layers: tuple[str, ...] = ()  # the name of each material's layer (a layered target; by material index)
    faces_um: tuple[float, ...] = ()  # the layers' faces along the axis at t = 0 (front, interfaces, rear)
    options: object = field(default=None, compare=False)  # the scene's description (a dataclass)

    def __post_init__(self):
        if not (math.isfinite(self.sample_ns) and self.sample_ns > 0):
            raise ValueError(f"SceneInfo.sample_ns={self.sample_ns!r} is not allowed; it must be a number > 0")
        off = [t for t in self.output_times_ns if abs(t / self.sample_ns - round(t / self.sample_ns)) > 1e-6
               or not 0 < t <= self.t_end_ns + 1e-9]
        if off:
            raise ValueError(f"SceneInfo.output_times_ns: {off} are not multiples of sample_ns={self.sample_ns} "
                             f"in (0, t_end_ns={self.t_end_ns}]")


class Simulation:
    """Particles, materials and a piston, advanced by contact-Riemann SPH.

    The particles are stored with the piston layer first. Time ``t_ns`` counts from 0 (for the
    laser scenes: the start of the laser pulse).

    ``geometry`` (2D): "planar" (plane strain in x-y) or "rz" (axisymmetric: x = r >= 0 from the
    axis, y = z; tishock.kernels.sph), where each particle's mass is its ring's
    (:meth:`ParticleSet.as_rings`) and the axis is the symmetry plane x = 0: ``mirror_x_um`` is
    (0, R) with a frictionless rigid wall at r = R, or (0, inf), the default there, for none.

    ``contact_groups``: one integer per material (default: all 0). Two materials of different
    groups touch without tension: their contacts open where they would pull (a flyer that leaves
    the target, a window that is not glued); within a group they are bonded.
    """

    def __init__(self, particles: ParticleSet, materials: list[Material], drive: PistonDrive | None = None,
                 options: SolverOptions = SolverOptions(), periodic_x_um: float | None = None,
                 mirror_x_um: tuple[float, float] | None = None, name: str = "simulation",
                 scene: SceneInfo | None = None, geometry: str = "planar", contact_groups=None):
        self.rt = runtime.current()
        self.name = name
        self.scene = scene  # what the runner needs to know of the scene (None: a bare simulation)
        self.materials = list(materials)
        self.options = options
        self.dim = particles.dim
        self.periodic_x = periodic_x_um
        self.geometry = _check_geometry(geometry, particles, periodic_x_um, mirror_x_um)
        if self.geometry == "rz" and mirror_x_um is None:
            mirror_x_um = (0.0, math.inf)
        self.mirror_x = _check_boundaries(particles, periodic_x_um, mirror_x_um)
        if not 0 < len(self.materials) <= sph.MATERIAL_CAPACITY:
            raise ValueError(f"{len(self.materials)} materials are not allowed; a scene takes 1 to "
                             f"{sph.MATERIAL_CAPACITY} (a layered target: one per layer)")
        if np.any(particles.mat < 0) or np.any(particles.mat >= len(self.materials)):
            raise ValueError(f"particle material indices must lie in [0, {len(self.materials) - 1}]")
        p, order = particles.ordered_drive_first()
        self.n = p.n
        self.n_drive = int(np.sum(p.drive >= 0))
        self.drive = drive or PistonDrive.constant(0.0)
        probe = _probe_particles(p, order, self.drive)
        if self.drive.lateral and self.dim != 2:
            raise ValueError(f"PistonDrive.lateral=True is not allowed in {self.dim}D: a piston pushing along x "
                             "needs a 2D scene (planar or rz)")
        if (options.piston_contact == "slip" and self.dim == 2 and self.n_drive and self.drive.mode == "velocity"
                and self.drive.probe is None):
            raise ValueError("piston_contact='slip' needs PistonDrive.probe: per column, the sample particle at the "
                             "driven face, which the column follows across the axis")
        if options.shock_impedance:
            without = [m.name for m in self.materials if m.eos.shock_slope is None]
            if without:
                raise ValueError(f"shock_impedance=True needs each material's Hugoniot slope s; the EoS of "
                                 f"{', '.join(without)} has none (ideal gas and linear Us-up EoS have one)")
        if scene is not None and scene.geometry != self.geometry:
            raise ValueError(f"SceneInfo.geometry={scene.geometry!r} is not the simulation's geometry={self.geometry!r}")
        if scene is not None and not 0 <= scene.sample_material < len(self.materials):
            raise ValueError(f"SceneInfo.sample_material={scene.sample_material!r} is not allowed; it must index one "
                             f"of the {len(self.materials)} materials")
        self.strength = any(m.has_strength for m in self.materials)
        self.contact_groups = _check_contact_groups(contact_groups, len(self.materials))
        self._build_solver(p, probe)
        self.t_ns = 0.0
        self.steps = 0
        self.wall_s = 0.0
        self.piston_work = 0.0  # energy the piston put in (MJ/kg x mass units)
        self.piston_impulse = np.zeros(self.dim)
        self.dt_ns = float("nan")
        self._evaluate(0.0, skip_at_rest=False)  # the kernel normalisation of the whole initial lattice
        self.dt_first_ns = self.solver.dt_cfl_ns()
        self.solver.copy_norm()
        # Skipping particles at rest is exact only if rest means no stress: the material starts
        # unstressed and still (P = 0, U = 0 exactly); otherwise (Sod's tube) every particle runs.
        f = self.state.download(["P", "U", "drive"])
        free = f["drive"] < 0
        self._skip_at_rest = bool(options.skip_at_rest and np.all(f["P"][free] == 0)
                                  and np.all(f["U"][free] == 0))

    def _build_solver(self, p: ParticleSet, probe: np.ndarray) -> None:
        """A solver from the pool (tishock.kernels.pool) for the options' kernel switches, loaded
        with the materials' tables and the drive, its particle state uploaded from p and its
        neighbour grid laid over the particles."""
        drive, options = self.drive, self.options
        switches = options.kernel_switches(self.dim, self.materials, drive.mode, self.periodic_x is not None,
                                           self.mirror_x is not None, self.geometry, drive.lateral)
        eos_params = _pad_rows([m.eos.params() for m in self.materials])
        str_params = np.array([m.strength.params() if m.has_strength else (0.0,) * Strength.N_PARAMS
                               for m in self.materials])
        limits = np.array([m.tension_limits() for m in self.materials])  # P floor, c^2 floor, spall
        slopes = np.array([m.eos.shock_slope or 0.0 for m in self.materials])
        D0 = float(np.max(p.spacing_um(self.geometry)))
        cell0 = self._cell_size(D0)
        lo, hi = self._padded_bounds(p.x.min(axis=0), p.x.max(axis=0), cell0)
        capacity = int(np.prod(np.ceil((hi - lo) / cell0) + 1) * 1.5) + 16
        self.solver = pool.take(switches, self.rt.real, self.n, capacity, drive.values.shape)
        self._hand_back = weakref.finalize(self, pool.give_back, self.solver)
        self.solver.load(self.n, options.h_factor, options.cfl, options.artificial_stress, self.periodic_x,
                         self.mirror_x, eos_params, str_params, limits, drive.values, drive.t0_ns, drive.dt_ns, probe,
                         slopes, tuple(m.eos.kind for m in self.materials), self.contact_groups)
        self.state = self.solver.s
        arrays = dict(x=p.x, U=p.U, rho=p.rho, e=p.e, mass=p.mass, mat=p.mat, drive=p.drive, kn=np.ones(self.n))
        if self.strength:
            arrays["S"] = np.zeros((self.n, self.state.n_S))
        self.state.upload(arrays)  # (every other field starts at zero: ParticleState.resize)
        self.grid = self.solver.grid
        self.grid.configure(lo, hi, cell0)

    # ---- grid management -----------------------------------------------------------------
    def _cell_size(self, D_max: float) -> float:
        """Cell side: the kernel support of the widest particle, 5 % slack."""
        return 2.0 * self.options.h_factor * D_max * 1.05

    def _padded_bounds(self, lo, hi, cell):
        lo = np.array(lo, dtype=np.float64) - 2 * cell
        hi = np.array(hi, dtype=np.float64) + 2 * cell
        if self.periodic_x is not None:
            lo[0], hi[0] = 0.0, self.periodic_x
        return lo, hi

    def _regrid(self) -> None:
        lo, hi = self.grid.bounds(self.state.x)
        cell = max(self.grid.cell_size_um(), self._cell_size(self.solver.max_spacing_um()))
        lo, hi = self._padded_bounds(lo, hi, cell)
        try:
            self.grid.configure(lo, hi, cell)
        except RuntimeError as err:
            raise SimulationError(f"step {self.steps}, t = {self.t_ns:.6g} ns: {err}") from None

    # ---- the step ------------------------------------------------------------------------
    _skip_at_rest = False  # decided after the first evaluation (see __init__)

    @property
    def sample(self) -> Material:
        """The material the scene's diagnostics read (SceneInfo.sample_material)."""
        if self.scene is None:
            raise ValueError(f"{self.name}: a bare simulation declares no sample material (it has no SceneInfo)")
        return self.materials[self.scene.sample_material]

    @property
    def skip_at_rest(self) -> bool:
        """Whether the rates of particles at rest are left out: the options' ``skip_at_rest``
        where the scene starts unstressed and still (decided when the simulation is built)."""
        return self._skip_at_rest

    def _evaluate(self, t_ns: float, skip_at_rest: bool = True) -> None:
        """Neighbour grid, EoS state (at time t), checks, and the rates at the current state."""
        for _ in range(3):
            if self.grid.build(self.state.x) & grid_mod.OUT_OF_GRID:
                self._regrid()
                continue
            status, bad = self.solver.check_state()
            if status & sph.BAD_STATE:
                raise SimulationError(self._bad_state_message(bad))
            if status & sph.CELL_TOO_SMALL:
                self._regrid()
                continue
            self.solver.rates_at(t_ns, skip_at_rest and self._skip_at_rest)
            return
        raise SimulationError(f"step {self.steps}: the neighbour grid could not be made to fit the particles")

    def _bad_state_message(self, i: int) -> str:
        """What is wrong with particle i (the loop guard's message): which quantity, its value."""
        names = ["x", "U", "rho", "e", "P"] + (["S"] if self.strength else [])
        f = {k: np.asarray(v[i], dtype=np.float64) for k, v in self.state.download(names).items()}
        if not np.all(np.isfinite(f["x"])):
            what = f"position x = {f['x']} um is not finite"
        elif not np.all(np.isfinite(f["U"])):
            what = f"velocity U = {f['U']} km/s is not finite"
        elif not (f["rho"] > 0):
            what = f"density rho = {float(f['rho']):.6g} g/cm^3 is not positive"
        elif not (f["e"] >= (floor := self.solver.energy_floor_MJkg()) and np.isfinite(f["e"])):
            what = (f"internal energy e = {float(f['e']):.6g} MJ/kg is not finite or below the floor {floor:.3g} "
                    f"(-{sph.E_FLOOR_FRACTION:g} u_max^2/2)")
        elif "S" in f and not np.all(np.isfinite(f["S"])):
            what = f"stress deviator S = {f['S']} GPa is not finite"
        elif not np.isfinite(f["P"]):
            what = f"pressure P = {float(f['P']):.6g} GPa is not finite"
        else:
            what = f"its sound speed is not real (c_b^2 <= 0 at rho = {float(f['rho']):.6g}, e = {float(f['e']):.6g})"
        return (f"step {self.steps}, t = {self.t_ns:.6g} ns: particle {i} (x = {f['x']} um, material "
                f"{self.materials[int(self.state.mat[i])].name}): {what}")

    def _fastest_particle(self) -> int:
        f = self.state.download(["D", "cl"])
        return int(np.argmin(f["D"] / np.maximum(f["cl"], 1e-300)))

    def _piston_power(self) -> tuple[float, np.ndarray]:
        if self.n_drive == 0:
            return 0.0, np.zeros(self.dim)
        power, force = self.solver.piston_load(self.n_drive)
        # the sample pulls the piston with F_i = m_i a_i; the piston pushes back with -F_i
        return -power, -force

    def _time_step(self, dt_max_ns: float | None) -> float:
        """The CFL step of the last state check (at most dt_max_ns), refused when it collapsed."""
        dt_cfl = self.solver.dt_cfl_ns()
        if not (dt_cfl > DT_FLOOR_FRACTION * self.dt_first_ns and math.isfinite(dt_cfl)):
            raise SimulationError(f"step {self.steps}, t = {self.t_ns:.6g} ns: the time step collapsed to "
                                  f"{dt_cfl:.3g} ns, below {DT_FLOOR_FRACTION:g} of the first step's "
                                  f"{self.dt_first_ns:.3g} ns (particle {self._fastest_particle()} has the "
                                  "shortest D/c_l)")
        return dt_cfl if dt_max_ns is None else min(dt_cfl, dt_max_ns)  # the last step lands on the end time

    def step(self, dt_max_ns: float | None = None) -> float:
        """One step of the CFL time step (at most dt_max_ns) by the options' integrator (see
        tishock.kernels.sph): "heun" evaluates the rates at the start and at the end of its first
        stage, "midpoint" once, at the half step it predicts with the previous step's rates (the
        state at the start of the step is checked all the same); returns dt (ns)."""
        t0 = time.perf_counter()
        self.solver.save_state()
        if self.options.integrator == "heun":
            self._evaluate(self.t_ns)
            dt = self._time_step(dt_max_ns)
            p1, f1 = self._piston_power()
            self.solver.advance(dt, 0.0, 1.0, 0)
            self._evaluate(self.t_ns + dt)
            p2, f2 = self._piston_power()
            self.solver.advance(dt, 0.5, 0.5, 0)
            power, force = 0.5 * (p1 + p2), 0.5 * (f1 + f2)
        else:
            status, bad = self.solver.check_state()
            if status & sph.BAD_STATE:
                raise SimulationError(self._bad_state_message(bad))
            dt = self._time_step(dt_max_ns)
            self.solver.advance(dt, 0.0, 0.5, 0)
            self._evaluate(self.t_ns + 0.5 * dt)
            power, force = self._piston_power()
            self.solver.advance(dt, 1.0, 1.0, 1)
        self.piston_work += dt * power
        self.piston_impulse += dt * force
        self.t_ns += dt
        self.steps += 1
        self.dt_ns = dt
        self.wall_s += time.perf_counter() - t0
        return dt

    def run(self, t_end_ns: float, callback=None, max_steps: int | None = None) -> None:
        """Step until t_end_ns (the last step is shortened to land on it). callback(sim) after each step."""
        while self.t_ns < t_end_ns * (1 - 1e-12):
            if max_steps is not None and self.steps >= max_steps:
                break
            self.step(dt_max_ns=t_end_ns - self.t_ns)
            if callback is not None:
                callback(self)

    # ---- read-out ------------------------------------------------------------------------
    def fields(self) -> dict[str, np.ndarray]:
        """Host copies of the particle data (float64), piston layer first."""
        names = ["x", "U", "rho", "e", "P", "mass", "mat", "drive", "theta_dot"]
        if self.strength:
            names += ["S", "eps_p"]
        if self.state.spall:
            names.append("failed")
        out = self.state.download(names)
        return {k: (v.astype(np.float64) if v.dtype.kind == "f" else v) for k, v in out.items()}

    def energy_books(self) -> dict[str, float]:
        """Energy and momentum books: what is in the particles against what the piston put in.

        E = sum m e (all) + sum m U^2/2 (free particles); its change must equal the piston work.
        """
        energy, momentum = self.solver.totals()
        return {"energy": energy, "momentum": momentum,
                "piston_work": self.piston_work, "piston_impulse": self.piston_impulse.copy()}

    # ---- checkpoints ----------------------------------------------------------------------
    def checkpoint(self) -> dict[str, np.ndarray]:
        """Everything the step loop evolves, as host arrays: the particle state (in the stored
        precision), time, step count, books and the grid geometry (which fixes the summation
        order), so that :meth:`restore` continues bit for bit on the same arch."""
        out = self.state.download(self._checkpoint_fields())
        out.update(t_ns=np.float64(self.t_ns), steps=np.int64(self.steps), wall_s=np.float64(self.wall_s),
                   piston_work=np.float64(self.piston_work), piston_impulse=self.piston_impulse.copy(),
                   dt_ns=np.float64(self.dt_ns), n=np.int64(self.n), precision=np.array(self.rt.precision),
                   **{f"grid_{k}": v for k, v in self.grid.geometry().items()})
        return out

    def _checkpoint_fields(self) -> list[str]:
        """The particle fields a checkpoint holds: the evolved state, and the last rates where the
        integrator takes its predictor from them ("midpoint")."""
        rates = self.state.rate_names() if self.options.integrator == "midpoint" else []
        return self.state.evolved_names() + rates

    def restore(self, ck: dict) -> None:
        """Load a :meth:`checkpoint` of a simulation built from the same scene."""
        if int(ck["n"]) != self.n or str(ck["precision"]) != self.rt.precision:
            raise ValueError(f"checkpoint of {int(ck['n'])} particles at {ck['precision']} does not fit this "
                             f"simulation ({self.n} particles at {self.rt.precision})")
        missing = [name for name in self._checkpoint_fields() if name not in ck]
        if missing:
            raise ValueError(f"the checkpoint has no {', '.join(missing)}: it was written by another solver "
                             "configuration (or an older tishock)")
        self.state.upload({name: ck[name] for name in self._checkpoint_fields()})
        self.state.kn_next.copy_from(self.state.kn)  # each stage takes the normalisation from *_next
        if self.state.artificial_stress:
            self.state.kf_next.copy_from(self.state.kf)
        self.t_ns, self.steps, self.wall_s = float(ck["t_ns"]), int(ck["steps"]), float(ck["wall_s"])
        self.piston_work, self.piston_impulse = float(ck["piston_work"]), np.array(ck["piston_impulse"])
        self.dt_ns = float(ck["dt_ns"])
        self.grid.set_geometry(ck["grid_origin"], float(ck["grid_cell"]), ck["grid_dims"], float(ck["grid_inv_cell"]))
        self.solver.measure_motion()  # the loop guard's energy floor is the restored motion's

    def close(self) -> None:
        """Hand the solver (its fields and compiled kernels) back to the pool for the next
        simulation (else done when this one is collected); the simulation is unusable after it."""
        self._hand_back()
        self.solver = self.state = self.grid = None


def _pad_rows(rows) -> np.ndarray:
    width = max(len(r) for r in rows)
    out = np.zeros((len(rows), width))
    for k, r in enumerate(rows):
        out[k, : len(r)] = r
    return out


def _check_geometry(geometry: str, particles: ParticleSet, periodic_x_um, mirror_x_um) -> str:
    """The geometry, after checking that the scene can take it (rz: 2D, every particle off the
    axis at x > 0, the axis as the first symmetry plane, not periodic)."""
    check_choice("geometry", geometry, sph.GEOMETRIES)
    if geometry == "rz":
        if particles.dim != 2:
            raise ValueError(f"geometry='rz' is only allowed in 2D (the particles are {particles.dim}D)")
        if periodic_x_um is not None:
            raise ValueError(f"geometry='rz' does not take periodic_x_um={periodic_x_um!r}: x is the radius")
        if mirror_x_um is not None and float(mirror_x_um[0]) != 0.0:
            raise ValueError(f"geometry='rz': mirror_x_um={mirror_x_um!r} must start at the axis, (0, R) or (0, inf)")
        if not np.all(particles.x[:, 0] > 0):
            raise ValueError(f"geometry='rz': every particle must lie off the axis (x = r > 0); the smallest r "
                             f"is {float(particles.x[:, 0].min()):.6g} um")
    return geometry


def _check_contact_groups(groups, n_materials: int) -> np.ndarray:
    """The materials' contact groups as integers (all 0 when not given), after checking them."""
    if groups is None:
        return np.zeros(n_materials, dtype=np.int32)
    g = np.asarray(groups)
    if g.shape != (n_materials,) or not np.issubdtype(g.dtype, np.integer):
        raise ValueError(f"contact_groups={list(np.atleast_1d(groups))!r} is not allowed; give one integer per "
                         f"material ({n_materials})")
    return g.astype(np.int32)


def _check_boundaries(particles: ParticleSet, periodic_x_um, mirror_x_um) -> tuple[float, float] | None:
    """The symmetry planes (a, b) as floats (b may be inf: one plane), after checking both boundary
    options."""
    if periodic_x_um is not None and particles.dim != 2:
        raise ValueError("periodic_x_um is only allowed in 2D")
    if mirror_x_um is None:
        return None
    a, b = (float(v) for v in mirror_x_um)
    if particles.dim != 2 or periodic_x_um is not None or not a < b:
        raise ValueError(f"mirror_x_um={mirror_x_um!r} is not allowed; it takes two planes a < b, in 2D, "
                         "without periodic_x_um")
    if np.any(particles.x[:, 0] < a) or np.any(particles.x[:, 0] > b):
        raise ValueError(f"mirror_x_um={mirror_x_um!r}: every particle must lie between the planes")
    return (a, b)


def _probe_particles(p: ParticleSet, order: np.ndarray, drive: PistonDrive) -> np.ndarray:
    """Per drive column, the stored index of the sample particle a pressure drive pushes on
    and a sliding face carries (zeros where the drive names none), after checking the columns
    against the drive table."""
    n_cols = drive.values.shape[0]
    if np.any(p.drive >= 0) and p.drive.max() >= n_cols:
        raise ValueError(f"piston columns go up to {p.drive.max()} but the drive table has {n_cols} columns")
    if drive.probe is None:
        return np.zeros(n_cols, dtype=np.int64)
    if len(drive.probe) != n_cols:
        raise ValueError(f"PistonDrive.probe names {len(drive.probe)} particles; the drive table has {n_cols} columns")
    where = np.argsort(order)  # position of each original particle in the stored order
    probe = where[np.asarray(drive.probe, dtype=np.int64)]
    if np.any(p.drive[probe] >= 0):
        raise ValueError("PistonDrive.probe must name sample particles, not piston particles")
    return probe
