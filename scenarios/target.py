"""A target a user describes: layers of any material along the drive axis, and one drive.

The layers are stacked from y = 0 along the drive axis (x in 1D, y in 2D) in the order given,
each with a material (a library name, tishock.materials, or a material table), a thickness, a
lateral extent (2D: the full width in the planar geometry, the radius in rz; the target's
``width_um`` if unset) and an initial velocity along the axis. Each layer's contact with the
layer before it is ``bonded`` (it carries tension, a glued window) or ``open`` (it carries
compression only and separates where it would pull: a flyer that leaves the target).

Drives (``drive``):

- ``velocity``: a piston layer (``n_piston_rows`` of the first layer's material) below the first
  layer moves at v(t), the table ``drive_t_ns`` / ``drive_values`` (km/s), held after its end;
- ``pressure``: the face of the first layer is pushed with P(t) (GPa, the same table);
- ``impact``: no piston; the layers move at their own initial velocities (a flyer onto a
  target, a plate onto a wall);
- ``laser``: the first layer is the ablator; its face is pushed with the ablation pressure of
  the laser (:class:`Laser`: scenarios.ablator.AblationPressure, the calibrated Lindl scaling
  that made the shipped v_P tables) at the spot's intensity I(x) (planar) or I(r) (rz) about the
  axis: a column of piston particles per particle column across the spot, each pushing with
  its own P(t, I). The ablator is hydrodynamic and cavitates (P >= 0), as in the ablator scene:
  released into vacuum it is a hot plasma.

``rear`` "free" leaves the last layer's rear face free; "wall" puts a rigid wall behind it (not
with a pressure drive). In 2D the target is symmetric about its axis x = 0: the planar target
is the half x >= 0 with the symmetry plane x = 0 (a line of width 2 x the half width), the rz
target the rings r >= 0 (tishock.kernels.sph), each with free lateral faces.

Each layer is a material of its own in the simulation (its index is the layer's), so every
diagnostic can name the layer it reads; ``sample`` names the layer of the wave table and the
fronts (default: the first layer that is at rest).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tishock import io
from tishock import materials as mat_lib
from tishock.ablator import spot_intensity
from tishock.checks import check_keys, is_number
from tishock.kernels.sph import MATERIAL_CAPACITY
from tishock.materials import Material
from tishock.particles import ParticleSet
from tishock.scenarios.ablator import AblationPressure
from tishock.simulation import PistonDrive, SceneInfo, Simulation, SolverOptions

GEOMETRIES = ("1d", "planar", "rz")
DRIVES = ("velocity", "pressure", "impact", "laser")
INTERFACES = ("bonded", "open")
REARS = ("free", "wall")
#: the thinnest layer, in particle sizes D
MIN_LAYER_PARTICLES = 4
#: a laser drive's solver options unless the scene sets its own: those of the ablator scene that
#: made the shipped v_P tables (scenarios.ablator), on which the ablation pressure was calibrated;
#: with the defaults ("average", midpoint) the ablator-diamond interface of the 6e12 W/cm^2
#: column peaks 10 % lower (D = 0.1 um)
LASER_OPTIONS = {"continuity": "contact", "integrator": "heun"}


def _bad(name: str, value, allowed: str):
    raise ValueError(f"{name}={value!r} is not allowed; it must be {allowed}")


@dataclass(frozen=True)
class Layer:
    """One layer of a target (units in the names)."""

    material: str | dict  # a library name (tishock.materials.names()), a material file (*.toml) or a table
    thickness_um: float
    name: str | None = None  # default: the material's name (numbered where repeated)
    velocity_kms: float = 0.0  # initial velocity along the drive axis (towards the later layers: > 0)
    interface: str = "bonded"  # the contact with the layer before it: "bonded" or "open"
    width_um: float | None = None  # 2D: full width (planar) or radius (rz); default the target's

    @staticmethod
    def from_dict(d: dict, where: str) -> "Layer":
        if not isinstance(d, dict):
            raise ValueError(f"{where}={d!r} is not allowed; it must be a table of keys and values")
        check_keys(where, d, [f.name for f in dataclasses.fields(Layer)])
        if "material" not in d or "thickness_um" not in d:
            raise ValueError(f"{where}: a layer needs material and thickness_um")
        return Layer(**d)

    def build_material(self, where: str) -> Material:
        """The layer's material: a library name, a material file (tishock.materials.load_file:
        a library entry's keys) or a table (tishock.materials.from_dict)."""
        if isinstance(self.material, str) and self.material.endswith(".toml"):
            return mat_lib.load_file(self.material)
        if isinstance(self.material, str):
            return mat_lib.get(self.material, f"{where}.material")
        return mat_lib.from_dict(self.material, f"{where}.material")


@dataclass(frozen=True)
class Laser:
    """The laser drive (a scene file's [scene.laser] table, its ablation pressure's numbers in
    [scene.laser.pressure]): peak intensity I0 (W/cm^2) of a super-Gaussian spot
    I(r) = I0 exp(-(r^2 / (2 R0^2))^order) about the axis (tishock.ablator.spot_intensity; the
    paper's R0 = 125 um, order 3), and the ablation pressure on the ablator's face,
    P(t, I) = calibration x P_Lindl(I) x g(t) (scenarios.ablator.AblationPressure: its defaults
    are the calibration on the paper's 1D column, tishock.commands.ablator). The calibration and
    A/2Z = 0.93 are a polystyrene (CH) ablator's; another ablator needs its own."""

    intensity_W_cm2: float
    R0_um: float = 125.0
    order: float = 3.0
    pressure: AblationPressure = AblationPressure()
    #: the drive table's sampling (ns)
    dt_ns: float = 0.01

    def __post_init__(self):
        if isinstance(self.pressure, dict):
            where = "laser.pressure"
            check_keys(where, self.pressure, [f.name for f in dataclasses.fields(AblationPressure)])
            try:
                object.__setattr__(self, "pressure", AblationPressure(**self.pressure))
            except (TypeError, ValueError) as err:
                raise ValueError(f"{where}: {err}") from None
        for name in ("intensity_W_cm2", "R0_um", "order", "dt_ns"):
            v = getattr(self, name)
            if not (is_number(v) and math.isfinite(v) and v > 0):
                _bad(f"laser.{name}", v, "a finite number > 0")
        if not self.intensity_W_cm2 <= 1e16:
            _bad("laser.intensity_W_cm2", self.intensity_W_cm2, "at most 1e16 W/cm^2 (the Lindl scaling's range)")

    @staticmethod
    def from_value(value) -> "Laser":
        """A Laser from itself or from a table of its keys; errors name the key."""
        if isinstance(value, Laser):
            return value
        if not isinstance(value, dict):
            _bad("laser", value, "a table of the laser's keys (intensity_W_cm2, R0_um, order, pressure)")
        check_keys("laser", value, [f.name for f in dataclasses.fields(Laser)])
        if "intensity_W_cm2" not in value:
            raise ValueError("laser: the laser drive needs intensity_W_cm2 (the spot's peak, W/cm^2)")
        return Laser(**value)

    def pressure_table_GPa(self, r_um: np.ndarray) -> tuple[np.ndarray, float]:
        """P(t, I(r)) for each column at r_um (rows), sampled every dt_ns from 0 to the end of
        the pulse's fall (held at zero after): (table, dt_ns)."""
        p = self.pressure
        t = np.arange(0.0, p.pulse_ns + p.fall_ns + 2 * self.dt_ns, self.dt_ns)
        I = spot_intensity(np.asarray(r_um, dtype=float), self.intensity_W_cm2, self.R0_um, order=self.order)
        return np.stack([p.pressure_GPa(t, i) for i in I]), self.dt_ns


@dataclass(frozen=True)
class TargetScene:
    """The validated description of a target and its drive (units in the names)."""

    layers: tuple
    geometry: str = "1d"
    drive: str = "velocity"
    drive_t_ns: tuple = (0.0,)  # the drive table's times (velocity, pressure); held after the last
    drive_values: tuple = (0.0,)  # km/s (velocity) or GPa (pressure) at drive_t_ns
    laser: Laser | None = None  # the laser drive's spot and ablation pressure (drive "laser")
    rear: str = "free"
    D_um: float = 1.0
    t_end_ns: float = 10.0
    output_times_ns: tuple = ()  # default: the end time
    sample_ns: float = 0.05  # the fronts and the face histories' sampling
    sample: str | None = None  # the layer the wave table and the fronts read
    width_um: float | None = None  # 2D: the layers' default width (planar) or radius (rz)
    strength: bool = True  # False: every layer hydrodynamic (its strength left out)
    n_piston_rows: int = 10
    # the solver's options (tishock.simulation.SolverOptions)
    cfl: float = SolverOptions.cfl
    h_factor: float = SolverOptions.h_factor
    continuity: str | None = None  # None: the drive's (LASER_OPTIONS with a laser, else SolverOptions')
    integrator: str | None = None  # the same
    artificial_stress: float = SolverOptions.artificial_stress
    reconstruction: str = SolverOptions.reconstruction
    shock_impedance: bool = SolverOptions.shock_impedance

    def __post_init__(self):
        layers = tuple(lay if isinstance(lay, Layer) else Layer.from_dict(lay, f"layers[{k}]")
                       for k, lay in enumerate(self.layers))
        object.__setattr__(self, "layers", layers)
        for name in ("drive_t_ns", "drive_values", "output_times_ns"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if self.laser is not None:
            object.__setattr__(self, "laser", Laser.from_value(self.laser))
        self._check()
        if not self.output_times_ns:
            object.__setattr__(self, "output_times_ns", (float(self.t_end_ns),))
        self.solver_options()

    # ---- checks ----
    def _check(self) -> None:
        if not 0 < len(self.layers) <= MATERIAL_CAPACITY:
            _bad("layers", [lay.material for lay in self.layers], f"1 to {MATERIAL_CAPACITY} layers")
        for name, allowed in (("geometry", GEOMETRIES), ("drive", DRIVES), ("rear", REARS)):
            if getattr(self, name) not in allowed:
                _bad(name, getattr(self, name), f"one of {', '.join(allowed)}")
        for name in ("D_um", "t_end_ns", "sample_ns"):
            v = getattr(self, name)
            if not (is_number(v) and math.isfinite(v) and v > 0):
                _bad(name, v, "a finite number > 0")
        if not (isinstance(self.n_piston_rows, int) and self.n_piston_rows >= 3):
            _bad("n_piston_rows", self.n_piston_rows, "an integer >= 3")
        names = self.layer_names()
        for k, lay in enumerate(self.layers):
            where = f"layers[{k}] ({names[k]})"
            if not (is_number(lay.thickness_um) and lay.thickness_um >= MIN_LAYER_PARTICLES * self.D_um):
                _bad(f"{where}.thickness_um", lay.thickness_um,
                     f"a number >= {MIN_LAYER_PARTICLES} D = {MIN_LAYER_PARTICLES * self.D_um:g} um")
            if not (is_number(lay.velocity_kms) and math.isfinite(lay.velocity_kms)):
                _bad(f"{where}.velocity_kms", lay.velocity_kms, "a finite number")
            if lay.interface not in INTERFACES:
                _bad(f"{where}.interface", lay.interface, f"one of {', '.join(INTERFACES)}")
            width = self.layer_width_um(k)
            if self.geometry == "1d":
                if lay.width_um is not None:
                    _bad(f"{where}.width_um", lay.width_um, "unset in the 1d geometry")
            elif not (is_number(width) and width >= 2 * MIN_LAYER_PARTICLES * self.D_um):
                _bad(f"{where}.width_um" if lay.width_um is not None else "width_um", width,
                     f"a number >= {2 * MIN_LAYER_PARTICLES} D in 2D (the layer's full width, or radius in rz)")
            lay.build_material(f"layers[{k}]")  # a bad material is refused before any particle exists
        if self.geometry == "1d" and self.width_um is not None:
            _bad("width_um", self.width_um, "unset in the 1d geometry")
        if self.sample is not None and self.sample not in names:
            _bad("sample", self.sample, f"one of the layers: {', '.join(names)}")
        if len(set(names)) != len(names):
            _bad("layers.name", names, "names that differ")
        if self.drive in ("velocity", "pressure"):
            t, v = np.asarray(self.drive_t_ns, dtype=float), np.asarray(self.drive_values, dtype=float)
            if len(t) != len(v) or len(t) < 1:
                _bad("drive_values", list(self.drive_values), f"as many values as drive_t_ns ({len(t)})")
            if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v)) and np.all(np.diff(t) > 0)):
                _bad("drive_t_ns", list(self.drive_t_ns), "finite, increasing times with finite values")
            if self.drive == "pressure" and self.rear == "wall":
                _bad("rear", self.rear, "'free' with a pressure drive")
        if (self.drive == "laser") != (self.laser is not None):
            _bad("laser", self.laser, "a [scene.laser] table with drive 'laser', and only then")
        if self.drive == "laser" and self.rear == "wall":
            _bad("rear", self.rear, "'free' with a laser drive")
        if self.drive == "impact" and not any(lay.velocity_kms != 0 for lay in self.layers):
            _bad("layers.velocity_kms", [lay.velocity_kms for lay in self.layers],
                 "nonzero for at least one layer with drive 'impact'")
        bad_times = [t for t in self.output_times_ns if not (0 < t <= self.t_end_ns + 1e-9)
                     or abs(t / self.sample_ns - round(t / self.sample_ns)) > 1e-6]
        if bad_times:
            _bad("output_times_ns", list(bad_times), f"multiples of sample_ns = {self.sample_ns} in (0, t_end_ns]")

    # ---- what the scene resolves ----
    def layer_names(self) -> list[str]:
        """Each layer's name: its own, else its material's (numbered where two share one)."""
        def material_name(m):
            if isinstance(m, str):
                return Path(m).stem if m.endswith(".toml") else m
            return m.get("name", "custom")

        base = [lay.name or material_name(lay.material) for lay in self.layers]
        return [b if lay.name or base.count(b) == 1 else f"{b}{base[:k + 1].count(b)}"
                for k, (b, lay) in enumerate(zip(base, self.layers))]

    def layer_width_um(self, k: int) -> float | None:
        lay = self.layers[k]
        return lay.width_um if lay.width_um is not None else self.width_um

    def sample_layer(self) -> int:
        """The layer the diagnostics read: the named one, else the first at rest, else the last."""
        names = self.layer_names()
        if self.sample is not None:
            return names.index(self.sample)
        at_rest = [k for k, lay in enumerate(self.layers) if lay.velocity_kms == 0]
        return at_rest[0] if at_rest else len(self.layers) - 1

    def faces_um(self) -> list[float]:
        """The layers' faces along the axis at t = 0: 0, then each layer's rear face."""
        return [0.0] + list(np.cumsum([lay.thickness_um for lay in self.layers]))

    def build_materials(self) -> list[Material]:
        """The layers' materials (hydrodynamic without ``strength``; a laser drive's ablator, the
        first layer, hydrodynamic and cavitating)."""
        mats = [lay.build_material(f"layers[{k}]") for k, lay in enumerate(self.layers)]
        mats = mats if self.strength else [m.with_strength(None) for m in mats]
        if self.drive == "laser":
            mats[0] = dataclasses.replace(mats[0].with_strength(None), P_min_GPa=0.0)
        return mats

    def contact_groups(self) -> list[int]:
        """Each layer's contact group: a new one after every open interface."""
        return list(np.cumsum([1 if (k > 0 and lay.interface == "open") else 0
                               for k, lay in enumerate(self.layers)]).astype(int))

    def solver_options(self) -> SolverOptions:
        """The solver's options: the scene's, and where it leaves the continuity or the integrator
        unset, the drive's (a laser: LASER_OPTIONS, else SolverOptions' defaults)."""
        own = {k: getattr(self, k) for k in LASER_OPTIONS if getattr(self, k) is not None}
        chosen = {**(LASER_OPTIONS if self.drive == "laser" else {}), **own}
        return SolverOptions(cfl=self.cfl, h_factor=self.h_factor, **chosen,
                             artificial_stress=self.artificial_stress, reconstruction=self.reconstruction,
                             shock_impedance=self.shock_impedance)

    @staticmethod
    def from_toml(path) -> "TargetScene":
        """A target from the [scene] table of a TOML file (its layers as [[scene.layers]])."""
        opts = io.read_scene_table(path)
        check_keys(f"{path}: [scene]", opts, [f.name for f in dataclasses.fields(TargetScene)])
        if "layers" not in opts:
            raise ValueError(f"{path}: a target needs its layers ([[scene.layers]] tables)")
        here = Path(path).resolve().parent  # material files are named relative to the scene file
        opts["layers"] = [dict(lay, material=str(here / lay["material"]))
                          if isinstance(lay, dict) and str(lay.get("material", "")).endswith(".toml") else lay
                          for lay in opts["layers"]]
        try:
            return TargetScene(**opts)
        except ValueError as err:
            raise ValueError(f"{path}: {err}") from None


def _rows(dim: int, lo_y: float, n_y: int, n_x: int, D: float, mat: Material, k: int, U: float,
          drive=-1) -> ParticleSet:
    """A block of particles: n_y rows from lo_y along the axis (2D: n_x columns from x = 0)."""
    lo, counts, U_vec = ([lo_y], [n_y], [U]) if dim == 1 else ([0.0, lo_y], [n_x, n_y], [0.0, U])
    return ParticleSet.lattice(dim, lo, counts, D, mat.rho0, mat.eos.e_ref, mat=k, drive=drive, U_kms=U_vec)


def _drive_table(scene: TargetScene, n_columns: int, probe: tuple | None,
                 column_r_um: np.ndarray | None = None) -> PistonDrive:
    """The piston columns' table: column 0 the front piston's v(t) or P(t) (zero with an impact
    drive), every further column a rigid wall at rest; sampled at a quarter of the table's finest
    interval (linear between its points, held after the last). ``probe``: the pressure drive's
    face particle. A laser drive: a front column at each of ``column_r_um`` (its distance from the
    axis) with its own ablation pressure, then the rigid columns; ``probe`` holds each front
    column's face particle."""
    if scene.drive == "impact":
        return PistonDrive.constant(0.0, n_columns=n_columns)
    if scene.drive == "laser":
        table, dt = scene.laser.pressure_table_GPa(column_r_um)
        values = np.zeros((n_columns, table.shape[1]))
        values[: len(table)] = table
        return PistonDrive(values=values, t0_ns=0.0, dt_ns=dt, mode="pressure", probe=probe)
    t = np.asarray(scene.drive_t_ns, dtype=float)
    v = np.asarray(scene.drive_values, dtype=float)
    dt = float(np.min(np.diff(t))) / 4 if len(t) > 1 else 1.0
    grid = np.arange(t[0], t[-1] + 0.5 * dt, dt) if len(t) > 1 else np.array([t[0], t[0] + dt])
    values = np.zeros((n_columns, len(grid)))
    values[0] = np.interp(grid, t, v)
    return PistonDrive(values=values, t0_ns=float(t[0]), dt_ns=dt, mode=scene.drive, probe=probe)


def setup(scene: TargetScene | None = None, **options) -> Simulation:
    """A ready simulation of a target: setup(TargetScene(...)) or setup(layers=[...], ...)."""
    scene = scene or TargetScene(**options)
    mats = scene.build_materials()
    D = scene.D_um
    dim = 1 if scene.geometry == "1d" else 2
    faces = scene.faces_um()
    blocks = []
    for k, lay in enumerate(scene.layers):
        n_y = int(round(lay.thickness_um / D))
        n_x = 0 if dim == 1 else int(round(0.5 * scene.layer_width_um(k) / D if scene.geometry == "planar"
                                            else scene.layer_width_um(k) / D))
        blocks.append(_rows(dim, faces[k], n_y, n_x, D, mats[k], k, lay.velocity_kms))
    nx0 = 0 if dim == 1 else int(round(blocks[0].x[:, 0].max() / D + 0.5))
    front = scene.drive in ("velocity", "pressure", "laser")
    wall = scene.rear == "wall"
    n_front = max(nx0, 1) if scene.drive == "laser" else 1  # the laser: a front column per particle column
    columns = n_front + int(wall)
    rows = scene.n_piston_rows
    if front:
        piston = _rows(dim, -rows * D, rows, nx0, D, mats[0], 0, 0.0, drive=0)
        if n_front > 1:
            piston.drive[:] = np.rint((piston.x[:, 0] - 0.5 * D) / D).astype(piston.drive.dtype)
        blocks.insert(0, piston)
    if wall:
        last = len(scene.layers) - 1
        n_x = 0 if dim == 1 else int(round(blocks[-1].x[:, 0].max() / D + 0.5))
        blocks.append(_rows(dim, faces[-1], rows, n_x, D, mats[last], last, 0.0, drive=columns - 1))
    particles = ParticleSet.concat(*blocks)
    probe, column_r = None, None
    first = np.flatnonzero((particles.drive < 0) & (particles.mat == 0))
    if scene.drive == "pressure":  # the first layer's face particle on the axis: the layer moves with it
        face = first[np.argmin(particles.x[first, dim - 1] + (particles.x[first, 0] if dim == 2 else 0.0))]
        probe = (int(face),)
    elif scene.drive == "laser":  # each column's face particle: each column moves with its own
        face_row = first[particles.x[first, dim - 1] == particles.x[first, dim - 1].min()]
        column_r = np.array([0.0]) if dim == 1 else np.sort(particles.x[face_row, 0])
        face_row = face_row[np.argsort(particles.x[face_row, 0])] if dim == 2 else face_row[:1]
        probe = tuple(int(k) for k in face_row)
    drive = _drive_table(scene, columns, probe, column_r)
    geometry = "planar" if scene.geometry == "1d" else scene.geometry
    if geometry == "rz":
        particles = particles.as_rings()
    sample = scene.sample_layer()
    info = SceneInfo(t_end_ns=scene.t_end_ns, output_times_ns=scene.output_times_ns, sample_ns=scene.sample_ns,
                     D_um=D, axis_length_um=faces[-1], sample_material=sample,
                     spot_x_um=None if dim == 1 else 0.0, gauges_um=(), lagrangian_gauges_um=(),
                     drive_starts_ns=drive.first_motion_ns() if front else 0.0,
                     rear_face_um=None if wall else faces[-1], geometry=geometry, options=scene,
                     layers=tuple(scene.layer_names()), faces_um=tuple(float(y) for y in faces))
    return Simulation(particles, mats, drive, scene.solver_options(), name=f"target_{scene.geometry}",
                      scene=info, geometry=geometry, mirror_x_um=None if dim == 1 else (0.0, math.inf),
                      contact_groups=scene.contact_groups())


def setup_file(path) -> Simulation:
    """A ready target simulation from a scene file (a run folder's scene.toml)."""
    return setup(TargetScene.from_toml(path))
