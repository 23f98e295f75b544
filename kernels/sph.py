"""Contact-Riemann SPH (Parshikov & Medin, JCP 180, 358 (2002)) with an optional stress deviator.

For each pair (i, j) within the kernel support, e = (x_j - x_i)/r, grad_i W_ij = |W'(r, h_ij)| e,
V_j = m_j/rho_j, and the acoustic Riemann problem on the contact (``riemann.contact_state``) gives
the contact velocity U*_ij and traction T*_ij. Then (PHYSICS.md section 2; tension positive)

    d theta_i/dt = 2 sum_j V_j (U*_ij - U_i) . grad_i W_ij            (theta_dot = div U)
    dU_i/dt      = (2/rho_i) sum_j V_j T*_ij |W'_ij|
    de_i/dt      = (2/rho_i) sum_j V_j T*_ij . (U*_ij - U_i) |W'_ij|
    L_i          = 2 sum_j V_j (U*_ij - U_i) (x) grad_i W_ij          (velocity gradient, L_ab = dU_a/dx_b)

and d ln(rho)/dt = -theta_dot. No artificial viscosity: the Riemann solver is the dissipation.
What each choice below replaced, and what the alternatives measured, is in docs/kernels.md.

The pair function (:meth:`ContactSPH.pair_terms`) goes by concern: the pair's geometry and weight
(``pair_weight``), its kind, computed once (``pair_kind``: SAMPLE_PAIR, WALL_PAIR with a piston
particle, PISTON_PAIR), the contact state of that kind (``contact_of_kind``: ``sample_contact``,
``stick_wall_contact``, ``slip_wall_contact``), the limits on the traction (``traction_limited``:
cavitation floor, an opened crack), the artificial stress (``artificial_traction``), and what the
pair exchanges (``pair_exchange``, with the work split of ``pair_work``). A new geometry's pair
terms (the hoop terms of an axisymmetric run) belong beside these, as local sources of their own.

Kernel normalisation. On a lattice the discrete sum B_i = sum_j V_j r_ij |W'_ij| e (x) e (the
identity in the continuum) is not the identity: tr(B)/dim = 1.022 in 1D and 0.991 in 2D for the
cubic spline at h = 1.2 D, and it changes by +-2 % as a 2D lattice is compressed along one axis.
So:
- the velocity gradient L (and theta_dot = tr L) is corrected by B^-1 (exact for linear fields;
  Randles & Libersky 1996, Bonet & Lok 1999);
- the pair weights of dU and de are divided by (n_i + n_j)/2, n = tr(B)/dim from the previous
  evaluation, clamped to [0.95, 1.05]: symmetric, so conservation is untouched; equal to the
  theta_dot normalisation in a uniform region, so de = -P dV holds there; and clamped, so the
  truncated sums at free surfaces (n ~ 0.5) are not "completed".
Pairs are antisymmetric (T*_ji = -T*_ij, same |W'| through the symmetric h_ij), so momentum
and total energy are conserved to round-off; every sum is a gather over the particle's own
neighbours in a fixed order (no floating-point atomics), so runs are reproducible.

Impedances. Normal solve: Z = rho c_l with c_l^2 = c_b^2 + 4G/(3 rho) when the material has
strength (the longitudinal wave is the fastest signal a normal jump launches, so its impedance
gives the upwind dissipation of that wave), Z = rho c_b for a fluid. Tangential solve (2D, with
strength): the shear impedance rho c_t = sqrt(rho G), the physical impedance of the transverse
wave; without strength the tangential velocity is the pair average and the shear traction is 0.

Continuity and work. "contact" takes theta_dot, L and the work term of de from the contact
velocity U*_ij, as the paper and Parshikov & Medin do. "average" (the default) uses the
pair-average velocity Ubar = (U_i + U_j)/2 in theta_dot, in L and in the work
de_i = sum T*.(Ubar - U_i) (at a piston wall the contact's own velocity: the wall's, or the free
face's where it lets go): the volume change and the work then agree pair by pair, total energy is
still conserved exactly (each pair exchanges T*.Ubar), and the Riemann traction T* carries the
dissipation (its Z (u_j - u_i) part is the upwind viscosity). The Riemann part of U*,
(s_j - s_i)/(Z_i + Z_j), is a volume-diffusion term that does not integrate to zero across a
shock where h, V and Z change. Between two materials (an interface of a layered target, whose
layers are materials of their own, two aluminium layers too) "average" takes U* too: there the pair
average is not where the interface moves (a stiff side against a soft one: U* stays with the stiff
side), and with it the first diamond particle behind 25 um of polystyrene pushed at 3 km/s sat at
121 GPa beside a 52 GPa plateau, over-compressed with 40 % of its Hugoniot energy, until its
release took its internal energy below zero (docs/targets.md). The ablator scene (polystyrene,
pressure drive) runs "contact".

The pair's heat. With the pair-average velocity both sides of a pair book the same work,
T*.(U_j - U_i)/2. Side i's stress does sigma_i e.(U_j - U_i)/2 of it, so its heat is
(T* - sigma_i e).(U_j - U_i)/2 = D/2 + X: half the pair's dissipation D and the exchange
X = ((sigma_j - sigma_i) e/2).(U_j - U_i)/2, which moves heat from the more compressed side to the
other while the pair closes. A pair that dissipates (D >= 0), between sample particles with
first-order states, keeps of the exchange only what leaves neither side below zero heat
(``riemann.heat_exchange_kept``: the idea of Owen's compatible energy, Int. J. Numer. Meth.
Fluids 75, 749 (2014)): where a compressed solid expands into a failed particle at zero pressure
nothing would give the heat back. The two sides' work still sums to T*.(U_j - U_i), so total
energy stays conserved. A pair with second-order contact states, or with D < 0, keeps the even
split.

Second-order contact states (``reconstruction = "second"``; "first" takes the particles' own).
A gather before the rates (``_gather(gradients=True)``) computes each particle's corrected
velocity and stress gradients gU, gsig (B^-1 corrected, exact for linear fields; the stress
gradient without piston contacts, whose frozen stress is no sample stress), each component
scaled so that the particle's value extrapolated over half its neighbourhood's reach stays inside
the range its neighbours span (``range_limited``: Barth-Jespersen). Each pair's contact solve
then takes, from each side, its outgoing characteristic (s - Z u from i, s + Z u from j, normal
and tangential) extrapolated to the pair's midpoint with those gradients and limited by minmod
against its change between the two particles (``riemann.characteristic_states``); the
impedances are the particles' own. Three places stay first order: piston contacts, pairs that
close faster than SHOCK_JUMP = 1 % of the longitudinal speed (a captured shock: its pairs close
at a fixed fraction of the jump whatever D, while a smooth compression's pairs close at D times
its strain rate), and particles without neighbours in range. The antisymmetry of the pair, and
so the conservation of momentum and energy, is kept bit for bit. Measured: order 1.85 on a smooth
pulse (first order: 0.83; ``scenarios/pulse``); +80 bytes per particle in 2D f64 (the two
gradients). The limiter is minmod.

Integration (``advance``: y = a y_n + (1 - a) y + c dt f, f the last rates), with ln(rho)
integrated (so rho stays positive) and the von Mises radial return applied after each stage;
dt = CFL min_i h_i / c_i at the start of the step. "heun": the two-stage SSP Runge-Kutta scheme,
y1 = y0 + dt f(y0), y = (y0 + y1 + dt f(y1))/2, two rates evaluations per step. "midpoint": the
explicit midpoint rule with the half step predicted from the previous step's (midpoint) rates,
y_1/2 = y0 + dt/2 f_(-1/2), y = y0 + dt f(y_1/2) (positions: x_1/2 = x0 + dt/2 U0), one rates
evaluation per step, second order (the predictor's error is O(dt^2), as Spheral's
CheapSynchronousRK2); its linear stability on the upwind advection operator ends at half of
Heun's Courant number, so it costs half as much at the same dt, not at the stability limit. Its
final stage books the kinetic energy's change, m dU.(U0 + U1)/2, against the work the rates were
evaluated with (at U_1/2) and puts the difference, m dt dU.(U_1/2 - U0 - dt dU/2), into e
(``advance(kinetic=1)``), so total energy is conserved to round-off (docs/speed.md).

Tension (``tension``): with ``artificial_stress`` = eps > 0, a pair where either side has a
positive principal stress adds the traction (f^4 - kf_ij) (R_i + R_j)/2 . e against the SPH
tensile instability (kf: the share of the kernel normalisation f^4 weights, from the previous
evaluation, so a regular lattice feels none of it). With ``spall``, a sample particle whose
largest principal stress exceeds its material's spall strength (with "principal_tensile_mean",
only under a tensile mean stress) fails (no deviator, no shear modulus, P >= 0); a contact of a
failed particle that would pull opens (no traction, volume change or work across it), and a
contact with a side without shear modulus slips (no tangential strain from it).

Axisymmetric geometry (``geometry = "rz"``, 2D: x = r from the axis, y = z along the drive;
PHYSICS.md section 10). A particle is a ring of mass m = 2 pi r rho A (A its area in the r-z
plane). Spheral's area-weighted form (LLNL Spheral, src/SPH/SolidSPHRZ.cc): the pair loop is the
planar one on the area masses m~ = m/(2 pi r) = rho A (``plane_mass``; each contact is the planar
Riemann problem along e_ij in the r-z plane), and the hoop terms enter as local sources
(``hoop_terms``): a_r += (S_rr - S_tt)/(rho r), a_z += S_rz/(rho r), theta_dot += U_r/r,
de += sigma_tt U_r/(rho r), the hoop rate in the deviator's trace, and S_tt = -(S_rr + S_zz) in
the von Mises invariant and the spall criterion (where plane strain has its S_zz). The axis is
the symmetry plane x = a = 0: mirror images (U_r and S_rz reversed) give U*_r = 0 on it. 1/r is
1/r_eff, r_eff = max(r, (AXIS_FLOOR^2 m/(2 pi rho))^(1/3)): a particle nearer the axis than
AXIS_FLOOR of its own spacing is taken at that distance (a length of the particle's own, where
Spheral's r/(r^2 + 0.25 h) adds a length to a length squared), and one that would cross the
axis is reflected (position and U_r), as its image would come in. Why this form: a uniform stress
with sigma_rr = sigma_tt stays at rest to round-off (the planar sums vanish on the lattice, the
sources vanish), and the rates of a linear velocity field are exact (B-corrected L), axis rows
included (tests/test_rz.py). What it conserves: each pair's exchange is antisymmetric in the
area-weighted sums (sum m~ U and sum m~ (e + U^2/2) change only by the sources); the ring totals
sum m U_z and sum m (e + U^2/2) are not conserved to round-off (a pair weighs r_i and r_j
differently), and their drift is measured (docs/rz.md). Rublev's conservative form (arXiv:
2507.05927: pair forces weighted by r* = (r_i + r_j)/2, only -sigma_tt/(rho r) local) conserves
them, but its pair sum of a uniform stress is sigma B e_r, not sigma e_r (tr B/2 = 0.991 on the
lattice), so a uniform stress does not stay at rest.

Piston particles (drive >= 0) move with a prescribed velocity along the shock axis, taken from a
table v[column, k] sampled uniformly in time (or set so that the piston applies a prescribed
pressure, see :meth:`ContactSPH._apply_drive`), and act on the sample as a moving rigid wall: a
contact between a sample and a piston particle is solved with infinite impedance on the piston
side (``riemann.contact_state_wall``), so the piston imposes its velocity and supplies the
traction the sample needs. Their own density, energy and deviator stay at their initial values
(the layer moves rigidly, so its lattice keeps its spacing and the kernel weights it lends the
sample stay right).

Along the driven face (2D with strength) the contact is ``piston_contact`` "stick" or "slip".
"stick" (the layer as the paper describes it) holds the face: the piston's infinite impedance acts
on the tangential problem too, so a face that flows sideways under the spot's edge is sheared at
the yield stress and heated (docs/tension.md). "slip" makes the face frictionless, as an ablator
plasma is: each column moves across the axis with its face particle (``PistonDrive.probe``), and
every sample-piston contact takes the tractions of the contact with the sample particle's mirror
image in the face (:meth:`ContactSPH.slip_wall_contact`), while its velocity stays the piston's
(so the energy books stay exact). The diamond scenes use "slip"; a bare Simulation "stick".
"""


import math
from dataclasses import dataclass

import numpy as np
import taichi as ti

from . import eos as eos_formulas
from . import riemann, smoothing
from . import strength as strength_formulas
from . import tension
from .fields import FieldSet
from .grid import CellGrid
from .state import ParticleState

#: solver status bits (the grid's is 1)
CELL_TOO_SMALL = 2
BAD_STATE = 4

#: clamp of the kernel normalisation n_i (see the module docstring)
NORM_MIN = 0.95
NORM_MAX = 1.05

#: particles slower than this fraction of the fastest one, ahead of every faster one, count as at
#: rest (their rates are not computed: ``rates(skip=1)``)
REST_FRACTION = 1e-12

#: the loop guard: a specific internal energy below -E_FLOOR_FRACTION u_max^2/2 (u_max: the
#: fastest particle) is unphysical: every tishock material has e >= 0 on its isentropes from the
#: reference state, and the scheme's work term keeps e >= 0 in every scene tested; the slack is
#: for round-off and the tension behind free surfaces, not for a broken energy balance
E_FLOOR_FRACTION = 0.01


def energy_floor(u2_max):
    """The loop guard's lowest specific internal energy (MJ/kg): -(E_FLOOR_FRACTION u_max^2/2
    + 1e-6), u_max^2 in (km/s)^2. Runs in kernels and on the host."""
    return -(E_FLOOR_FRACTION * 0.5 * u2_max + 1e-6)

#: entries of each material's EoS parameter vector
N_EOS_PARAMS = 24
#: the most materials (layers) one scene may have: the materials' tables are this long, so that a
#: solver serves a scene of any number of materials up to it (its kernels compile once per set of
#: EoS kinds, not per material count)
MATERIAL_CAPACITY = 16

#: the EoS kinds the kernels evaluate (the registry of tishock.kernels.eos)
EOS_FORMULAS = eos_formulas.FORMULAS

#: second-order contact states switch to first order in a pair that closes faster than this
#: fraction of its mean longitudinal sound speed: a captured shock (its pairs close at a fixed
#: fraction of the jump, whatever D), not a smooth compression (whose pairs close at D times its
#: strain rate) (module docstring)
SHOCK_JUMP = 0.01

#: the kinds of pair (:meth:`ContactSPH.pair_kind`): two sample particles, a sample particle and a
#: piston particle (the driven face), two piston particles
SAMPLE_PAIR, WALL_PAIR, PISTON_PAIR = 0, 1, 2

#: the contact states: the two particles' own ("first" order) or extrapolated to the contact ("second")
RECONSTRUCTIONS = ("first", "second")

#: the 2D geometries: "planar" (plane strain, x-y) or "rz" (axisymmetric about the axis x = 0:
#: x = r, y = z, particles are rings; module docstring)
GEOMETRIES = ("planar", "rz")

#: rz: a particle nearer the axis than AXIS_FLOOR times its own spacing is taken at that distance
#: (in its area mass and its hoop terms): r_eff = max(r, (AXIS_FLOOR^2 m / (2 pi rho))^(1/3)), the
#: distance at which r = AXIS_FLOOR sqrt(A) with its area A = m/(2 pi r rho) (:meth:`ContactSPH.axis_distance`)
AXIS_FLOOR = 0.1

#: the sample's contact with the piston layer along the driven face (2D with strength): "stick"
#: (the piston holds the face: no slip) or "slip" (no shear traction: the ablator is a fluid)
PISTON_CONTACTS = ("stick", "slip")


@dataclass(frozen=True)
class KernelSwitches:
    """The kernels' compile-time choices (derived from the solver options by
    tishock.simulation.SolverOptions.kernel_switches, which holds their defaults): each distinct value (with the precision) compiles its
    own kernels, once per process (tishock.kernels.pool). Every number the kernels read (h_factor,
    the CFL number, the artificial stress's eps, the period, the symmetry planes, the drive table,
    the particle and cell counts) is a value set by :meth:`ContactSPH.load`, not part of this."""

    dim: int
    eos_kinds: tuple[str, ...]  # the EoS kinds the materials use (each once, sorted: any number of materials)
    strength: bool  # any material with a deviator
    continuity: str  # velocity in theta_dot and L: "average" or "contact" (see module doc)
    drive_mode: str  # the piston table holds velocities (km/s) or pressures (GPa)
    artificial_stress: bool  # the artificial stress against the tensile instability is on
    spall: bool  # a material has a spall strength: particles fail (the ``failed`` flag)
    reconstruction: str  # the contact's states: the particles' own ("first") or extrapolated ("second")
    piston_contact: str  # 2D, along the driven face: "stick" (no slip) or "slip" (free slip, mirror image)
    periodic: bool  # periodic along x (2D)
    mirror: bool  # symmetry planes x = a, b bound the domain (2D)
    geometry: str  # 2D: "planar" (plane strain) or "rz" (axisymmetric about x = 0, the plane a); 1D: "planar"
    shock_impedance: bool  # sample contacts solved with the two-shock impedance (module docstring)
    drive_axis: int  # the piston's direction: dim - 1 (the shock axis) or, in 2D, 0 (x; in rz the radius)

    def __post_init__(self):
        for kind in self.eos_kinds:
            if kind not in EOS_FORMULAS:
                raise ValueError(f"eos kind {kind!r} is not known; choose one of {', '.join(EOS_FORMULAS)}")
        if self.reconstruction not in RECONSTRUCTIONS:
            raise ValueError(f"reconstruction={self.reconstruction!r} is not allowed; choose one of "
                             f"{', '.join(RECONSTRUCTIONS)}")
        if (self.mirror or self.periodic) and self.dim != 2 or (self.mirror and self.periodic):
            raise ValueError("periodic_x and mirror_x (symmetry planes) are only allowed in 2D, and not together")
        if self.geometry not in GEOMETRIES:
            raise ValueError(f"geometry={self.geometry!r} is not allowed; choose one of {', '.join(GEOMETRIES)}")
        if self.geometry == "rz" and not (self.dim == 2 and self.mirror):
            raise ValueError("geometry 'rz' needs 2D and the axis as a symmetry plane (mirror)")
        if self.drive_axis not in range(self.dim):
            raise ValueError(f"drive_axis={self.drive_axis!r} is not allowed in {self.dim}D; it must lie in 0..{self.dim - 1}")
        if self.dim == 1 and self.piston_contact != "stick":  # one face in 1D: the same kernels
            object.__setattr__(self, "piston_contact", "stick")


@ti.data_oriented
class ContactSPH:
    """The physics step over its own :class:`ParticleState` (``s``): EoS, contact fluxes,
    deviator, integrator. Built for a :class:`KernelSwitches`, a precision and capacities (particles,
    grid cells, drive columns and samples); :meth:`load` gives it a scene's numbers."""

    def __init__(self, switches: KernelSwitches, real, capacity: int, grid_capacity: int,
                 drive_capacity: tuple[int, int]):
        config = self.cfg = switches
        self.second = config.reconstruction == "second"
        self.dim = config.dim
        self.real = real
        self.n_mat = 0  # the scene's materials (:meth:`load`), at most MATERIAL_CAPACITY
        self.periodic, self.mirror = config.periodic, config.mirror
        self.rz = config.geometry == "rz"
        self.axis = config.drive_axis  # the piston's direction: the shock axis (x in 1D, y in 2D) or x
        self.traction_drive = config.drive_mode == "pressure"
        # the free-slip face's own contact (a pressure drive's wall already carries no shear)
        self.slip_face = (config.piston_contact == "slip" and self.dim == 2 and config.strength
                          and not self.traction_drive)
        self.s = ParticleState(capacity, config.dim, real, config.strength, config.artificial_stress, config.spall,
                               gradients=self.second, rz=self.rz)
        self.capacity = self.s.capacity
        self.drive_capacity = tuple(int(k) for k in drive_capacity)
        cols = self.drive_capacity[0]
        fs = self.fields = FieldSet()
        cap = MATERIAL_CAPACITY
        self.mat_kind = fs.field(ti.i32, cap)  # the material's EoS kind: its index in the switches' eos_kinds
        self.mat_eos = fs.field(ti.types.vector(N_EOS_PARAMS, real), cap)
        self.mat_str = fs.field(ti.types.vector(6, real), cap)  # (G, poisson, constant-poisson flag, Y0, H, Y_max)
        self.mat_pmin, self.mat_c2_floor = (fs.field(real, cap) for _ in range(2))
        self.mat_spall = fs.field(ti.types.vector(3, real), cap)  # (spall strength, tensile-mean flag, failed c^2 floor)
        self.mat_slope = fs.field(real, cap)  # the Hugoniot's Us-up slope s (the two-shock impedance)
        self.mat_group = fs.field(ti.i32, cap)  # contact group: across groups no tension (open interfaces)
        self.drive_table = fs.field(real, self.drive_capacity)
        self.drive_probe = fs.field(ti.i32, cols)
        self.drive_col_v, self.drive_col_P = (fs.field(real, cols) for _ in range(2))
        self.dt_min, self.active_cut, self.u2_max, self.D_max = (fs.field(real) for _ in range(4))
        self.status, self.bad_particle = fs.field(ti.i32), fs.field(ti.i32)
        self.sum_real = fs.field(ti.f64)
        self.sum_vec = fs.field(ti.types.vector(self.dim, ti.f64))
        # the scene's numbers (:meth:`load`): the drive table's extent and time axis, and the
        # solver's constants in the form the formulas take them (products formed on the host, as
        # the constants they replace were, so that a run is the same bit for bit)
        self.drive_cols, self.drive_nt = fs.field(ti.i32), fs.field(ti.i32)
        self.drive_t0, self.drive_inv_dt = fs.field(real), fs.field(real)
        self.half_h_factor = fs.field(real)  # h_ij = half_h_factor (D_i + D_j)
        self.reach_factor = fs.field(real)  # the widest support of i's pairs: reach_factor (D_i + D_max)
        self.support = fs.field(real)  # SUPPORT h_factor: the support in units of D
        self.cfl_h = fs.field(real)  # dt = cfl_h D / c_l
        self.eps_art = fs.field(real)  # the artificial stress's eps
        self.f_ref = fs.field(real)  # the kernel shape at the initial spacing, w(1/h_factor)
        self.plane_a, self.plane_b = fs.field(real), fs.field(real)  # the symmetry planes
        self.period = fs.field(real)  # the period along x
        fs.finalize()
        self.grid = CellGrid(self.capacity, self.dim, grid_capacity, real, 0.0 if config.periodic else None)
        self.key = (config, real)  # what the pool matches a scene by
        mat = ti.types.matrix(self.dim, self.dim, real)
        vec = ti.types.vector(self.dim, real)
        gsig = ti.types.matrix(self.s.n_S, self.dim, real)
        #: particle i's state as each of its pairs reads it (:meth:`own_state`; gU, gsig: its
        #: gradients, zero in first order)
        self.own_t = ti.types.struct(U=vec, rho=real, D=real, Z=real, Zt=real, sig=mat, R=mat, wall=real, n=real,
                                     gU=mat, gsig=gsig, mat=ti.i32)
        #: a neighbour's (or its mirror image's) velocity and stress, and their changes along the
        #: pair's separation from its gradients (zero in first order) (:meth:`image_state`)
        self.nb_t = ti.types.struct(U=vec, sig=mat, dU=vec, dsig=mat)

    def fits(self, n: int, grid_capacity: int, drive_shape: tuple[int, int]) -> bool:
        """Whether a scene of n particles, this many grid cells and this drive table fits."""
        return (n <= self.capacity and grid_capacity <= self.grid.capacity
                and all(k <= c for k, c in zip(drive_shape, self.drive_capacity)))

    def load(self, n: int, h_factor: float, cfl: float, artificial_stress: float, periodic_x: float | None,
             mirror_x: tuple[float, float] | None, eos_params: np.ndarray, strength_params: np.ndarray,
             tension_limits: np.ndarray, drive_values: np.ndarray, drive_t0_ns: float, drive_dt_ns: float,
             drive_probe: np.ndarray, shock_slopes: np.ndarray, material_kinds: tuple[str, ...],
             contact_groups: np.ndarray | None = None) -> None:
        """Take a scene: n particles (their values are uploaded to ``s`` next), the solver's
        numbers, the materials' tables (a row each, at most MATERIAL_CAPACITY) and the drive
        table v[column, k] at t0 + k dt, each material's Hugoniot slope s (the two-shock
        impedance's), its EoS kind (one of the switches' eos_kinds) and its contact group
        (default all 0: a contact between two groups carries no tension; the groups are values,
        not a switch, so a scene with open interfaces shares its kernels with one without)."""
        table = np.atleast_2d(np.asarray(drive_values, dtype=np.float64))
        if table.shape[1] < 2:
            table = np.repeat(table, 2, axis=1)
        if not self.fits(n, 0, table.shape):
            raise ValueError(f"a scene of {n} particles and a {table.shape} drive table does not fit a solver "
                             f"built for {self.capacity} particles and {self.drive_capacity}")
        if (periodic_x is not None) != self.periodic or (mirror_x is not None) != self.mirror:
            raise ValueError("periodic_x and mirror_x must match the kernel switches the solver was built for")
        unknown = [k for k in material_kinds if k not in self.cfg.eos_kinds]
        if not 0 < len(material_kinds) <= MATERIAL_CAPACITY or unknown:
            raise ValueError(f"materials of EoS kinds {list(material_kinds)} do not fit a solver built for "
                             f"{list(self.cfg.eos_kinds)} and at most {MATERIAL_CAPACITY} materials")
        self.n_mat = len(material_kinds)
        self.s.resize(n)
        self.grid.reset(n, periodic_x)
        full = np.zeros(self.drive_capacity)
        full[: table.shape[0], : table.shape[1]] = table
        probe = np.zeros(self.drive_capacity[0], dtype=np.int32)
        probe[: table.shape[0]] = np.asarray(drive_probe, dtype=np.int32).reshape(table.shape[0])

        def rows(a, width=None):  # a table of one row per material, padded to the capacity
            a = np.asarray(a, dtype=np.float64).reshape(self.n_mat, -1)
            full = np.zeros((MATERIAL_CAPACITY, width or a.shape[1]))
            full[: self.n_mat, : a.shape[1]] = a
            return full if width or a.shape[1] > 1 else full[:, 0]

        # per material (rows of tension_limits): pressure floor, squared-sound-speed floor
        # (cavitating fluids only), spall strength (GPa; 1e30: none), its criterion's flag and a
        # failed particle's squared-sound-speed floor
        limits = np.asarray(tension_limits, dtype=np.float64).reshape(self.n_mat, 5)
        groups = np.zeros(self.n_mat) if contact_groups is None else contact_groups
        plane_a, plane_b = mirror_x if mirror_x is not None else (0.0, 0.0)
        self.fields.write({
            self.drive_table: full, self.drive_probe: probe,
            self.drive_cols: table.shape[0], self.drive_nt: table.shape[1],
            self.drive_t0: float(drive_t0_ns), self.drive_inv_dt: 1.0 / float(drive_dt_ns),
            self.half_h_factor: 0.5 * h_factor, self.reach_factor: smoothing.SUPPORT * 0.5 * h_factor,
            self.support: smoothing.SUPPORT * h_factor, self.cfl_h: cfl * h_factor, self.eps_art: artificial_stress,
            self.f_ref: float(smoothing.cubic_spline_shape(1.0 / h_factor)), self.plane_a: plane_a,
            self.plane_b: plane_b, self.period: periodic_x if periodic_x is not None else 0.0, self.u2_max: 0.0,
            self.mat_kind: rows([self.cfg.eos_kinds.index(k) for k in material_kinds]).astype(np.int32),
            self.mat_eos: rows(eos_params, N_EOS_PARAMS), self.mat_str: rows(strength_params, 6),
            self.mat_pmin: rows(np.maximum(limits[:, 0], -1e30)), self.mat_c2_floor: rows(limits[:, 1]),
            self.mat_spall: rows(np.stack([np.minimum(limits[:, 2], 1e30), limits[:, 3], limits[:, 4]], axis=1), 3),
            self.mat_slope: rows(shock_slopes), self.mat_group: rows(groups).astype(np.int32)})

    # ---- the piston table -----------------------------------------------------------------
    @ti.func
    def drive_value(self, col, t):
        """Linear interpolation of the drive table row col at time t (held outside the table)."""
        s = (t - self.drive_t0[None]) * self.drive_inv_dt[None]
        k = ti.min(ti.max(ti.cast(ti.floor(s), ti.i32), 0), self.drive_nt[None] - 2)
        w = ti.min(ti.max(s - k, 0.0), 1.0)
        return (1.0 - w) * self.drive_table[col, k] + w * self.drive_table[col, k + 1]

    @ti.kernel
    def _apply_drive(self, t: ti.f64):
        """Set the velocity of every piston particle at time t, after :meth:`_prepare`.

        Velocity drive: the table value. Pressure drive (the table holds P_drive in GPa): the
        contacts with the piston carry the traction -P_drive (``riemann.contact_state_wall``), and
        the piston layer moves with the contact velocity of the column's probe particle s (the
        sample particle at the driven face), v = U_s + (P_drive + sigma_s)/Z_s along the axis
        (sigma_s = -P_s + S_s, Z_s = rho_s c_l), so it stays on the face it drives.

        With ``piston_contact`` "slip" (2D) each column also moves across the axis with its probe
        particle, so the face slides over a layer that stays under it (a layer fixed across the
        axis would drag a sliding face through its slanted contacts, which approach on one side
        and recede on the other), and the shear traction is that of the face's mirror image
        (:meth:`slip_wall_contact`).
        """
        for col in range(self.drive_cols[None]):
            val = self.drive_value(col, ti.cast(t, self.real))
            if ti.static(self.traction_drive):
                self.drive_col_P[col] = val
                p = self.drive_probe[col]
                sig = self.stress(p)[self.axis, self.axis]
                Z = self.s.rho[p] * self.s.cl[p]
                val = self.s.U[p][self.axis] + (val + sig) / Z
            self.drive_col_v[col] = val
        for i in range(self.s.n_live[None]):
            col = self.s.drive[i]
            if col >= 0:
                v = ti.Vector.zero(self.real, self.dim)
                v[self.axis] = self.drive_col_v[col]
                if ti.static(self.cfg.piston_contact == "slip" and self.dim == 2):
                    v[1 - self.axis] = self.s.U[self.drive_probe[col]][1 - self.axis]
                self.s.U[i] = v

    @ti.kernel
    def _measure_motion(self):
        """The fastest particle's U^2 (the energy floor's scale) and the region the waves have
        reached: up to the farthest particle moving faster than REST_FRACTION of the fastest one
        (ahead of it the discrete front's tail, which decays by about a decade per 3 D, is below
        that), plus 1.5 kernel supports (``active_cut``)."""
        self.u2_max[None] = 0.0
        for i in range(self.s.n_live[None]):
            ti.atomic_max(self.u2_max[None], self.s.U[i].norm_sqr())
        self.active_cut[None] = ti.cast(-1e30, self.real)
        u2_rest = self.u2_max[None] * REST_FRACTION * REST_FRACTION
        for i in range(self.s.n_live[None]):
            if self.s.U[i].norm_sqr() > u2_rest:
                ti.atomic_max(self.active_cut[None], self.s.x[i][self.axis])
        self.active_cut[None] += self.support[None] * self.D_max[None] * 1.5

    # ---- per-particle state from the EoS ---------------------------------------------------
    @ti.func
    def eos_state(self, m, rho, e):
        P = ti.cast(0.0, self.real)
        c2 = ti.cast(0.0, self.real)
        for kind in ti.static(range(len(self.cfg.eos_kinds))):  # the formula of material m's kind
            if self.mat_kind[m] == kind:
                pk = self.mat_eos[m]
                params = [pk[q] for q in ti.static(range(N_EOS_PARAMS))]
                P, c2 = EOS_FORMULAS[self.cfg.eos_kinds[kind]](rho, e, params)
        return P, c2

    @ti.func
    def plane_mass(self, j):
        """The mass the pair sums weigh particle j by: its own, or in rz its ring's per radian and
        unit radius, m/(2 pi r_eff) = rho A (A its area in the r-z plane; Spheral's area-weighted
        form, module docstring), set by the state check."""
        m = self.s.mass[j]
        if ti.static(self.rz):
            m = self.s.area_mass[j]
        return m

    @ti.func
    def axis_distance(self, i):
        """rz: r_eff = max(r, (AXIS_FLOOR^2 m / (2 pi rho))^(1/3)), the particle's distance from the
        axis, at least AXIS_FLOOR times its own spacing sqrt(A) (A = m/(2 pi r_eff rho) there)."""
        floor = ti.pow(AXIS_FLOOR * AXIS_FLOOR * self.s.mass[i] / (2.0 * math.pi * self.s.rho[i]), 1.0 / 3.0)
        return ti.max(self.s.x[i][0], floor)

    @ti.func
    def spacing(self, i):
        """D_i = (V_i)^(1/dim), V = m_i/rho_i (rz: the area A = m~_i/rho_i): the particle's own length scale."""
        V = self.plane_mass(i) / self.s.rho[i]
        D = V
        if ti.static(self.dim == 2):
            D = ti.sqrt(V)
        return D

    @ti.kernel
    def _prepare(self):
        """EoS state and shear modulus of every particle; the CFL time step and checks (the
        status bits and the bad particle start clear: 0 and -1)."""
        self.status[None] = 0
        self.bad_particle[None] = -1
        self.dt_min[None] = ti.cast(1e30, self.real)
        self.D_max[None] = 0.0
        e_floor = energy_floor(self.u2_max[None])
        for i in range(self.s.n_live[None]):
            m = self.s.mat[i]
            rho = self.s.rho[i]
            P, c2 = self.eos_state(m, rho, self.s.e[i])
            self.s.P[i] = ti.max(P, self.mat_pmin[m])
            failed = 0
            c2 = ti.max(c2, self.mat_c2_floor[m])
            if ti.static(self.cfg.spall):
                failed = self.fail_in_tension(i, c2)
                if failed != 0:  # it bears no tension: expanded, it has a cavitating fluid's floor
                    c2 = ti.max(c2, self.mat_spall[m][2])
            e = self.s.e[i]
            finite = (self.s.x[i].norm_sqr() < 1e60 and self.s.U[i].norm_sqr() < 1e60 and ti.abs(P) < 1e30
                      and e < 1e30)
            if ti.static(self.cfg.strength):
                finite = finite and self.s.S[i].norm_sqr() < 1e60
            if not (finite and c2 > 0.0 and rho > 0.0 and e >= e_floor):  # NaN fails every comparison
                ti.atomic_or(self.status[None], BAD_STATE)
                ti.atomic_max(self.bad_particle[None], i)
            cl2 = ti.max(c2, 0.0)
            if ti.static(self.cfg.strength):
                sp = self.mat_str[m]
                G = strength_formulas.shear_modulus(rho * c2, sp[0], sp[1], sp[2]) * ti.cast(failed == 0, self.real)
                self.s.Zt[i] = ti.sqrt(rho * G)
                cl2 += 4.0 / 3.0 * G / rho
            self.s.cl[i] = ti.sqrt(cl2)
            if ti.static(self.rz):
                self.s.area_mass[i] = self.s.mass[i] / (2.0 * math.pi * self.axis_distance(i))
            D = self.spacing(i)
            self.s.D[i] = D
            ti.atomic_max(self.D_max[None], D)
            ti.atomic_min(self.dt_min[None], self.cfl_h[None] * D / self.s.cl[i])
        if self.support[None] * self.D_max[None] > self.grid.cell_size[None]:
            self.status[None] |= CELL_TOO_SMALL

    @ti.func
    def fail_in_tension(self, i, c2):
        """Spall (module tension): a sample particle fails for good where its largest principal
        stress exceeds its material's spall strength (under its criterion,
        :func:`tension.fails_in_tension`), or where its EoS has passed the spinodal, c_b^2 below
        the failed floor (1 % of the reference value, materials.Material.tension_limits: a hot
        liquid released sideways far into expansion, where dP/drho -> 0 and no homogeneous state
        bears tension). A failed one has no deviator, no shear modulus
        and no tension (P >= 0), and its contacts carry no tension (:meth:`pair_terms`). Returns
        the failure flag."""
        if self.s.drive[i] < 0 and self.s.failed[i] == 0:
            sig1 = -self.s.P[i]
            if ti.static(self.cfg.strength):
                S = self.s.S[i]
                if ti.static(self.dim == 1):
                    sig1 = tension.largest_principal_uniaxial(self.s.P[i], S[0])
                else:
                    sig1 = tension.largest_principal_plane(self.s.P[i], S[0], S[1], S[2])
            limit = self.mat_spall[self.s.mat[i]]
            if tension.fails_in_tension(sig1, self.s.P[i], limit[0], limit[1]) or c2 < limit[2]:
                self.s.failed[i] = 1
        if self.s.failed[i] != 0:
            self.s.P[i] = ti.max(self.s.P[i], 0.0)
            if ti.static(self.cfg.strength):
                self.s.S[i] = ti.Vector.zero(self.real, self.s.n_S)
        return self.s.failed[i]

    # ---- the contact fluxes ----------------------------------------------------------------
    @ti.func
    def clamped_norm(self, i):
        return ti.min(ti.max(self.s.kn[i], NORM_MIN), NORM_MAX)

    @ti.func
    def stress(self, i):
        """Cauchy stress sigma = -P I + S (in-plane block in 2D; sigma_xx in 1D)."""
        sig = -self.s.P[i] * ti.Matrix.identity(self.real, self.dim)
        if ti.static(self.cfg.strength):
            S = self.s.S[i]
            if ti.static(self.dim == 1):
                sig[0, 0] += S[0]
            else:
                sig[0, 0] += S[0]
                sig[1, 1] += S[1]
                sig[0, 1] += S[2]
                sig[1, 0] += S[2]
        return sig

    @ti.kernel
    def _gather(self, skip: ti.i32, gradients: ti.template()):
        """A gather over every particle's neighbours (and their mirror images): the rates dU, de,
        theta_dot (and dS) of the current state, or, with ``gradients``, the corrected velocity
        and stress gradients gU, gsig the second-order contact states of the rates then use.

        skip = 1: particles beyond ``active_cut`` along the axis (more than 1.5 kernel supports
        ahead of the farthest particle moving faster than REST_FRACTION of the fastest one, see
        :meth:`_measure_motion`) are at rest among particles at rest: their rates (and gradients)
        are zero to that fraction and are not computed. Their kernel normalisation keeps the value
        of the last full evaluation (the lattice has not moved). Piston particles get no gradients
        (their contacts take first-order states).
        """
        for i in range(self.s.n_live[None]):
            xi = self.s.x[i]
            left_out = skip and xi[self.axis] > self.active_cut[None]
            if ti.static(gradients):
                left_out = left_out or self.s.drive[i] >= 0
            if left_out:
                self.zero_outputs(i, gradients)
                continue
            own = self.own_state(i)
            acc_U = ti.Vector.zero(self.real, self.dim)
            acc_e = ti.cast(0.0, self.real)
            acc_L = ti.Matrix.zero(self.real, self.dim, self.dim)
            acc_B = ti.Matrix.zero(self.real, self.dim, self.dim)
            acc_F = ti.cast(0.0, self.real)
            acc_Bs = ti.Matrix.zero(self.real, self.dim, self.dim)
            acc_S = ti.Matrix.zero(self.real, self.s.n_S, self.dim)
            # the neighbourhood's range of each velocity and stress component, and its reach
            U_lo, U_hi = own.U, own.U
            sig_lo = self.stress_components(own.sig)
            sig_hi = sig_lo
            r_max = ti.cast(0.0, self.real)
            # candidates farther than the widest possible support are dropped before any of their
            # state is read (two thirds of the 3^dim cells' particles)
            reach = self.reach_factor[None] * (own.D + self.D_max[None])
            reach2 = reach * reach
            # the neighbours themselves (image 0), then their images in the symmetry planes x = a
            # (image 1) and x = b (image 2), each found from the cell of i's own image in that plane
            # (a loop at run time, not unrolled: the pair code is compiled once, not once per image)
            for image in range(ti.static(3 if self.mirror else 1)):
                xq = xi
                near = True
                if ti.static(self.mirror):
                    if image > 0:
                        a = self.mirror_plane(image)
                        xq[0] = 2.0 * a - xi[0]
                        near = ti.abs(xi[0] - a) < reach
                if near:
                    c = self.grid.home_cell(xq)
                    for k_row in range(self.grid.n_rows):
                        b1, e1, b2, e2 = self.grid.row_span(c, k_row)
                        for q in range(e1 - b1 + e2 - b2):
                            j = self.grid.sorted[ti.select(q < e1 - b1, b1 + q, b2 + q - (e1 - b1))]
                            d = self.image_separation(xi, j, image)
                            if (image > 0 or j != i) and d.norm_sqr() < reach2:
                                nb = self.image_state(j, image, d, ti.static(self.second and not gradients))
                                if ti.static(gradients):
                                    dB, dBs, dL, dS = self.gradient_terms(j, d, nb, own)
                                    acc_B += dB
                                    acc_Bs += dBs
                                    acc_L += dL
                                    acc_S += dS
                                    if dB.trace() > 0.0:  # a neighbour within the support
                                        r_max = ti.max(r_max, d.norm())
                                        U_lo, U_hi = ti.min(U_lo, nb.U), ti.max(U_hi, nb.U)
                                        if dBs.trace() > 0.0:
                                            comps = self.stress_components(nb.sig)
                                            sig_lo, sig_hi = ti.min(sig_lo, comps), ti.max(sig_hi, comps)
                                else:
                                    dB, dF, dL, dU, de = self.pair_terms(i, j, d, nb, own)
                                    acc_B += dB
                                    acc_F += dF
                                    acc_L += dL
                                    acc_U += dU
                                    acc_e += de
            if ti.static(gradients):
                self.s.gU[i] = self.range_limited(self.corrected_gradient(acc_L, acc_B), own.U, U_lo, U_hi, r_max)
                self.s.gsig[i] = self.range_limited(self.corrected_gradient(acc_S, acc_Bs),
                                                    self.stress_components(own.sig), sig_lo, sig_hi, r_max)
            else:
                dU = 2.0 / own.rho * acc_U
                de = 2.0 / own.rho * acc_e
                L = 2.0 * self.corrected_gradient(acc_L, acc_B)
                theta_dot = L.trace()
                D_tt = ti.cast(0.0, self.real)
                if ti.static(self.rz):
                    D_tt, a_hoop, de_hoop = self.hoop_terms(i, own)
                    dU += a_hoop
                    de += de_hoop
                    theta_dot += D_tt
                self.s.dU[i] = dU
                self.s.de[i] = de
                self.s.theta_dot[i] = theta_dot
                self.s.kn_next[i] = acc_B.trace() / self.dim
                if ti.static(self.cfg.artificial_stress):
                    self.s.kf_next[i] = acc_F / ti.max(acc_B.trace(), 1e-30)
                if ti.static(self.cfg.strength):
                    self.s.dS[i] = self.deviator_rate(i, L, D_tt)

    @ti.func
    def hoop_terms(self, i, own):
        """rz: the hoop strain rate D_tt = U_r/r and the local sources of the area-weighted form
        (Spheral, SolidSPHRZ; PHYSICS.md section 10), added to the planar pair sums:

            a_r += (S_rr - S_tt)/(rho r),  a_z += S_rz/(rho r)     (the pressure cancels)
            de  += sigma_tt D_tt / rho,     sigma_tt = -P + S_tt,  S_tt = -(S_rr + S_zz)
            theta_dot += D_tt                                     (d ln rho/dt = -div U)

        with 1/r = 1/r_eff (:meth:`axis_distance`, the area mass's own). Returns (D_tt, a, de)."""
        inv_r = 2.0 * math.pi * self.s.area_mass[i] / self.s.mass[i]
        D_tt = own.U[0] * inv_r
        sig_tt = -self.s.P[i]
        a = ti.Vector.zero(self.real, self.dim)
        if ti.static(self.cfg.strength):
            S = self.s.S[i]
            S_tt = -(S[0] + S[1])
            sig_tt += S_tt
            a[0] = (S[0] - S_tt) * inv_r / own.rho
            a[1] = S[2] * inv_r / own.rho
        return D_tt, a, sig_tt * D_tt / own.rho

    @ti.func
    def zero_outputs(self, i, gradients: ti.template()):
        """The rates (or the gradients) of a particle the gather leaves out: zero."""
        if ti.static(gradients):
            self.s.gU[i] = ti.Matrix.zero(self.real, self.dim, self.dim)
            self.s.gsig[i] = ti.Matrix.zero(self.real, self.s.n_S, self.dim)
        else:
            self.s.dU[i] = ti.Vector.zero(self.real, self.dim)
            self.s.de[i] = 0.0
            self.s.theta_dot[i] = 0.0
            if ti.static(self.cfg.strength):
                self.s.dS[i] = ti.Vector.zero(self.real, self.s.n_S)

    @ti.func
    def own_state(self, i):
        """What every pair of particle i reads of i (:attr:`own_t`), computed once per evaluation."""
        rho = self.s.rho[i]
        sig = self.stress(i)
        Zt = ti.cast(0.0, self.real)
        if ti.static(self.cfg.strength):
            Zt = self.s.Zt[i]
        gU = ti.Matrix.zero(self.real, self.dim, self.dim)
        gsig = ti.Matrix.zero(self.real, self.s.n_S, self.dim)
        if ti.static(self.second):
            gU = self.s.gU[i]
            gsig = self.s.gsig[i]
        return self.own_t(U=self.s.U[i], rho=rho, D=self.s.D[i], Z=rho * self.s.cl[i], Zt=Zt,
                          sig=sig, R=self.artificial_stress(sig), wall=ti.cast(self.s.drive[i] >= 0, self.real),
                          n=self.clamped_norm(i), gU=gU, gsig=gsig, mat=self.s.mat[i])

    @ti.func
    def mirror_plane(self, image):
        """x of the symmetry plane of image 1 (x = a) or image 2 (x = b)."""
        return ti.select(image == 1, self.plane_a[None], self.plane_b[None])

    @ti.func
    def image_separation(self, xi, j, image):
        """x_j - x_i for neighbour j itself (image 0: the minimum image along periodic x) or for its
        image in the symmetry plane x = a (image 1) or x = b (image 2)."""
        xj = self.s.x[j]
        d = self.grid.separation(xi, xj)
        if ti.static(self.mirror):
            if image > 0:
                xj[0] = 2.0 * self.mirror_plane(image) - xj[0]
                d = xj - xi
        return d

    @ti.func
    def image_state(self, j, image, d, slopes: ti.template()):
        """Velocity and stress of neighbour j itself or of its mirror image (U_x and the shear
        stress reversed), as :attr:`nb_t`; with ``slopes``, also their changes over the
        separation d (x_j - x_i) from j's gradients (for an image: j's change over d mirrored,
        mirrored back), which the second-order contact states take."""
        Uj = self.s.U[j]
        sig_j = self.stress(j)
        dU = ti.Vector.zero(self.real, self.dim)
        dsig = ti.Matrix.zero(self.real, self.dim, self.dim)
        mirrored = False
        if ti.static(self.mirror):
            mirrored = image > 0
        if ti.static(slopes):
            dj = d
            if mirrored:
                dj[0] = -dj[0]
            dU = self.s.gU[j] @ dj
            dsig = self.stress_matrix(self.s.gsig[j] @ dj)
        if mirrored:
            Uj[0] = -Uj[0]
            sig_j[0, 1] = -sig_j[0, 1]
            sig_j[1, 0] = -sig_j[1, 0]
            dU[0] = -dU[0]
            dsig[0, 1] = -dsig[0, 1]
            dsig[1, 0] = -dsig[1, 0]
        return self.nb_t(U=Uj, sig=sig_j, dU=dU, dsig=dsig)

    @ti.func
    def stress_components(self, sig):
        """(sigma_xx, sigma_yy, sigma_xy) of an in-plane stress (sigma_xx in 1D): the rows of gsig."""
        if ti.static(self.dim == 2):
            return ti.Vector([sig[0, 0], sig[1, 1], sig[0, 1]])
        else:
            return ti.Vector([sig[0, 0]])

    @ti.func
    def stress_matrix(self, comps):
        """The symmetric in-plane stress of :meth:`stress_components`."""
        if ti.static(self.dim == 2):
            return ti.Matrix([[comps[0], comps[2]], [comps[2], comps[1]]])
        else:
            return ti.Matrix([[comps[0]]])

    @ti.func
    def range_limited(self, grad, q, lo, hi, r_max):
        """The gradient (rows: components of q) scaled, row by row, so that q extrapolated with it
        over half the neighbourhood's reach, in any direction, stays inside the range [lo, hi] the
        neighbourhood spans (Barth & Jespersen, AIAA 89-0366 (1989), in the neighbour-range form
        of meshless Godunov codes; bounded here by |grad| r_max/2, so that a linear field keeps its
        whole gradient): no new extremum at a shock or at the precursor, where the pair limiter
        alone keeps the gradient that spans the front."""
        out = grad
        for a in ti.static(range(grad.n)):
            g = ti.Vector([grad[a, b] for b in ti.static(range(self.dim))])
            reach = 0.5 * g.norm() * r_max
            room = ti.min(hi[a] - q[a], q[a] - lo[a])
            scale = ti.cast(1.0, self.real)
            if reach > room:
                scale = room / reach
            for b in ti.static(range(self.dim)):
                out[a, b] = grad[a, b] * scale
        return out

    @ti.func
    def gradient_terms(self, j, d, nb, own):
        """Neighbour j's contributions to particle i's gradient sums (``own``: i's state): B, the
        stress's B (without piston contacts: the frozen piston's stress is no sample stress, so
        the stress gradient next to it is one-sided), sum V_j (U_j - U_i) (x) e |W'| and the
        same of the stress components; corrected by B^-1 (:meth:`corrected_gradient`) they are
        the velocity and stress gradients, exact for linear fields."""
        dB = ti.Matrix.zero(self.real, self.dim, self.dim)
        dBs = ti.Matrix.zero(self.real, self.dim, self.dim)
        dL = ti.Matrix.zero(self.real, self.dim, self.dim)
        dS = ti.Matrix.zero(self.real, self.s.n_S, self.dim)
        r = d.norm()
        h = self.half_h_factor[None] * (own.D + self.s.D[j])
        if r < smoothing.SUPPORT * h and r > 0.0:
            e = d / r
            w = self.plane_mass(j) / self.s.rho[j] * smoothing.cubic_spline_dwdr_abs(r, h, self.dim)
            dB = (w * r) * e.outer_product(e)
            dL = w * (nb.U - own.U).outer_product(e)
            if self.s.drive[j] < 0:
                dBs = dB
                dS = w * (self.stress_components(nb.sig) - self.stress_components(own.sig)).outer_product(e)
        return dB, dBs, dL, dS

    @ti.func
    def pair_terms(self, i, j, d, nb, own):
        """The contributions of neighbour j (separation d = x_j - x_i; ``nb``: its velocity and
        stress, its own or its mirror image's, :meth:`image_state`) to particle i's sums B,
        tr(B f^n) (the artificial stress's share of the normalisation), L, dU and de; ``own``:
        particle i's :meth:`own_state`. The pair's weight (:meth:`pair_weight`), its kind
        (:meth:`pair_kind`), the contact state of that kind (:meth:`contact_of_kind`), the limits
        on its traction (:meth:`traction_limited`), the artificial stress
        (:meth:`artificial_traction`), then what the pair exchanges (:meth:`pair_exchange`)."""
        dB = ti.Matrix.zero(self.real, self.dim, self.dim)
        dF = ti.cast(0.0, self.real)
        dL = ti.Matrix.zero(self.real, self.dim, self.dim)
        dU = ti.Vector.zero(self.real, self.dim)
        de = ti.cast(0.0, self.real)
        inside, r, h, e, w = self.pair_weight(own, j, d)
        if inside:
            dB = (w * r) * e.outer_product(e)
            kind = self.pair_kind(own.wall, j)
            un, sn, ut, st, second = self.contact_of_kind(kind, i, j, d, e, nb, own)
            sn, opened = self.traction_limited(i, j, sn)
            slip = self.slips(own, j)
            U_star = un * e
            T_star = sn * e
            if ti.static(self.dim == 2):
                tv = ti.Vector([-e[1], e[0]])
                U_star += ut * tv
                T_star += st * tv
            if ti.static(self.cfg.artificial_stress):
                dF_art, T_art = self.artificial_traction(i, j, kind, r, h, w, e, own.R, nb.sig, opened, slip)
                dF = dF_art
                T_star += T_art
            # the pair average moves the volume and the work only within one material (module doc)
            mean = False
            if ti.static(self.cfg.continuity == "average"):
                mean = kind == SAMPLE_PAIR and own.mat == self.s.mat[j]
            dL, dU, de = self.pair_exchange(kind, mean, j, w, e, own, nb.U, nb.sig, U_star, T_star, slip, second)
            if opened:  # an open crack: no traction, no volume change, no work across it
                dL = ti.Matrix.zero(self.real, self.dim, self.dim)
                dU = ti.Vector.zero(self.real, self.dim)
                de = 0.0
        return dB, dF, dL, dU, de

    @ti.func
    def pair_weight(self, own, j, d):
        """(inside, r, h_ij, e, w) of the pair: inside the support (0 < r < SUPPORT h_ij, h_ij =
        h_factor (D_i + D_j)/2), e = d/r, w = V_j |W'(r, h_ij)| (zero outside)."""
        e = ti.Vector.zero(self.real, self.dim)
        w = ti.cast(0.0, self.real)
        r = d.norm()
        h = self.half_h_factor[None] * (own.D + self.s.D[j])
        inside = r < smoothing.SUPPORT * h and r > 0.0
        if inside:
            e = d / r
            w = self.plane_mass(j) / self.s.rho[j] * smoothing.cubic_spline_dwdr_abs(r, h, self.dim)
        return inside, r, h, e, w

    @ti.func
    def pair_kind(self, wall_i, j):
        """SAMPLE_PAIR (two sample particles), WALL_PAIR (a sample particle and a piston particle)
        or PISTON_PAIR (two piston particles), from i's wall flag and j's drive column."""
        return ti.cast(wall_i, ti.i32) + ti.cast(self.s.drive[j] >= 0, ti.i32)

    @ti.func
    def contact_of_kind(self, kind, i, j, d, e, nb, own):
        """(u_n*, s_n*, u_t*, s_t*, second) on the pair's contact (tangential: 2D), by its kind:
        the acoustic Riemann problem between two sample particles (:meth:`sample_contact`), the
        face of a free-slip piston (:meth:`slip_wall_contact`), or a rigid wall that holds the face
        (:meth:`stick_wall_contact`, and between two piston particles). ``second``: the states
        were extrapolated to the contact (second order)."""
        un, sn = ti.cast(0.0, self.real), ti.cast(0.0, self.real)
        ut, st = ti.cast(0.0, self.real), ti.cast(0.0, self.real)
        second = False
        if kind == SAMPLE_PAIR:
            un, sn, ut, st, second = self.sample_contact(i, j, d, e, nb, own)
        else:
            if ti.static(self.slip_face):
                if kind == WALL_PAIR:
                    un, sn, ut, st = self.slip_wall_contact(e, own.U, nb.U, own.sig, nb.sig, own.Z,
                                                            self.s.rho[j] * self.s.cl[j], own.Zt, self.s.Zt[j], own.wall)
                else:
                    un, sn, ut, st = self.stick_wall_contact(i, j, e, nb, own)
            else:
                un, sn, ut, st = self.stick_wall_contact(i, j, e, nb, own)
        return un, sn, ut, st, second

    @ti.func
    def sample_contact(self, i, j, d, e, nb, own):
        """(u_n*, s_n*, u_t*, s_t*, second) between two sample particles: ``riemann.contact_state``
        on the normal and (2D, with strength, where a side has shear impedance) the tangential
        problem, from the particles' own states or, in second order where the pair is no
        captured shock (it closes slower than SHOCK_JUMP of the longitudinal speed), from their
        characteristic states extrapolated to the contact (``riemann.characteristic_states``).
        Without shear impedance the tangential velocity is the pair average and the shear 0."""
        Zj = self.s.rho[j] * self.s.cl[j]
        un_i, un_j = own.U.dot(e), nb.U.dot(e)
        sn_i, sn_j = e.dot(own.sig @ e), e.dot(nb.sig @ e)
        dU_i = ti.Vector.zero(self.real, self.dim)
        dsig_i = ti.Matrix.zero(self.real, self.dim, self.dim)
        second = False
        if ti.static(self.second):
            closing = un_i - un_j
            second = closing < SHOCK_JUMP * 0.5 * (self.s.cl[i] + self.s.cl[j])
            if second:
                dU_i = own.gU @ d
                dsig_i = self.stress_matrix(own.gsig @ d)
                sn_i, sn_j = riemann.characteristic_states(un_i, un_j, sn_i, sn_j, own.Z, Zj, e.dot(dU_i), e.dot(nb.dU),
                                                           e.dot(dsig_i @ e), e.dot(nb.dsig @ e))
        Zn_i, Zn_j = own.Z, Zj
        if ti.static(self.cfg.shock_impedance):
            Zn_i, Zn_j = self.shock_impedances(i, j, own, Zj, un_i - un_j)
        un, sn = riemann.contact_state(un_i, un_j, sn_i, sn_j, Zn_i, Zn_j)
        tv, ut_i, ut_j, Ztj, ut, st, sheared = self.tangential_sides(e, own, nb, j)
        if sheared:
            st_i, st_j = tv.dot(own.sig @ e), tv.dot(nb.sig @ e)
            if ti.static(self.second):
                if second:
                    st_i, st_j = riemann.characteristic_states(ut_i, ut_j, st_i, st_j, own.Zt, Ztj, tv.dot(dU_i),
                                                               tv.dot(nb.dU), tv.dot(dsig_i @ e), tv.dot(nb.dsig @ e))
            ut, st = riemann.contact_state(ut_i, ut_j, st_i, st_j, own.Zt, Ztj)
        return un, sn, ut, st, second

    @ti.func
    def shock_impedances(self, i, j, own, Zj, closing):
        """The normal problem's impedances of a closing pair (``shock_impedance``): each side's
        rho (c_l + s u_close/2), s its material's Hugoniot slope (Us = c0 + s u_p; an ideal gas's
        strong-shock (gamma + 1)/2), u_close/2 the jump each side takes to the contact of a
        symmetric collision: the two-shock approximation of Dukowicz, J. Comput. Phys. 61, 119
        (1985), which gives the strong shock's traction rho0 Us u_p where the acoustic rho c_l
        (the limit u_close -> 0) gives almost none (a cold gas: Noh's problem, PHYSICS.md 10)."""
        half_close = 0.5 * ti.max(closing, 0.0)
        return (own.Z + own.rho * self.mat_slope[self.s.mat[i]] * half_close,
                Zj + self.s.rho[j] * self.mat_slope[self.s.mat[j]] * half_close)

    @ti.func
    def tangential_sides(self, e, own, nb, j):
        """The tangential problem's two sides (2D): the tangent t = (-e_y, e_x), u_t of i and j,
        j's shear impedance, the contact state without shear (the pair-average u_t, s_t = 0) and
        whether the problem is solved (``sheared``: with strength, where a side has shear
        impedance). In 1D all zero and not sheared."""
        tv = ti.Vector.zero(self.real, self.dim)
        ut_i, ut_j, Ztj = ti.cast(0.0, self.real), ti.cast(0.0, self.real), ti.cast(0.0, self.real)
        ut, st = ti.cast(0.0, self.real), ti.cast(0.0, self.real)
        sheared = False
        if ti.static(self.dim == 2):
            tv = ti.Vector([-e[1], e[0]])
            ut_i, ut_j = own.U.dot(tv), nb.U.dot(tv)
            ut = 0.5 * (ut_i + ut_j)
            if ti.static(self.cfg.strength):
                Ztj = self.s.Zt[j]
                sheared = own.Zt + Ztj > 0.0
        return tv, ut_i, ut_j, Ztj, ut, st, sheared

    @ti.func
    def stick_wall_contact(self, i, j, e, nb, own):
        """(u_n*, s_n*, u_t*, s_t*) of a contact with a piston particle that holds the face
        (``riemann.contact_state_wall``: infinite impedance on the wall's side; a pressure drive's
        wall imposes its traction, -P_drive of the column): the wall imposes its velocity, normal
        and tangential, and lets go where it would pull. Two piston particles get the ordinary
        contact state (they exchange nothing: :meth:`pair_exchange`)."""
        wall_j = ti.cast(self.s.drive[j] >= 0, self.real)
        Zj = self.s.rho[j] * self.s.cl[j]
        s_wall = ti.cast(0.0, self.real)
        if ti.static(self.traction_drive):
            s_wall = -self.drive_col_P[ti.max(self.s.drive[i], self.s.drive[j], 0)]
        un, sn = riemann.contact_state_wall(own.U.dot(e), nb.U.dot(e), e.dot(own.sig @ e), e.dot(nb.sig @ e), own.Z, Zj,
                                            own.wall, wall_j, self.traction_drive, s_wall)
        tv, ut_i, ut_j, Ztj, ut, st, sheared = self.tangential_sides(e, own, nb, j)
        if sheared:
            ut, st = riemann.contact_state_wall(ut_i, ut_j, tv.dot(own.sig @ e), tv.dot(nb.sig @ e), own.Zt, Ztj,
                                                own.wall, wall_j, self.traction_drive, 0.0, False)
        return un, sn, ut, st

    @ti.func
    def traction_limited(self, i, j, sn):
        """(s_n*, opened): the normal traction no more tensile than the weaker side's pressure
        floor allows (cavitation, spall; no floor for materials without one), and, with spall, a
        contact of a failed particle that would pull opened (no traction; :meth:`pair_terms`
        then takes out its volume change and work, while it stays in the normalisation B, so the
        volume change of the closed contacts is not scaled up to complete the missing ones). The
        failure flags are read only for a contact in tension. A contact
        between two materials of different contact groups (layers that may separate: a flyer, a
        window that is not glued) opens the same way where it would pull: the interface carries
        compression and no tension."""
        sn = ti.min(sn, -ti.max(self.mat_pmin[self.s.mat[i]], self.mat_pmin[self.s.mat[j]]))
        opened = False
        if sn > 0.0:
            opened = self.mat_group[self.s.mat[i]] != self.mat_group[self.s.mat[j]]
            if ti.static(self.cfg.spall):
                opened = opened or self.s.failed[i] + self.s.failed[j] > 0
            if opened:
                sn = 0.0
        return sn, opened

    @ti.func
    def slips(self, own, j):
        """Whether the contact slips: a side without shear modulus (a fluid, a failed particle)
        carries no shear traction, so the contact's tangential motion strains neither side (2D
        with strength; a solid's deviator would otherwise grow from it with no work booked)."""
        slip = False
        if ti.static(self.dim == 2 and self.cfg.strength):
            slip = own.Zt * self.s.Zt[j] == 0.0
        return slip

    @ti.func
    def artificial_traction(self, i, j, kind, r, h, w, e, R_i, sig_j, opened, slip):
        """(dF, T_art): the pair's share of tr(B f^n), w r f^n with f = w(r/h)/w(1/h_factor), and the
        artificial stress's traction (module tension) (f^n - kf_ij) (R_i + R_j)/2 . e, where either
        side is in tension, between sample particles on a closed contact (normal only across a
        slipping contact, whose shear work would not be booked)."""
        T_art = ti.Vector.zero(self.real, self.dim)
        f = smoothing.cubic_spline_shape(r / h) / self.f_ref[None]
        fn = tension.artificial_stress_weight(f)
        R_sum = R_i + self.artificial_stress(sig_j)
        if R_sum.norm_sqr() > 0.0 and kind == SAMPLE_PAIR and not opened:
            T_art = (0.5 * (fn - 0.5 * (self.s.kf[i] + self.s.kf[j]))) * (R_sum @ e)
            if slip:
                T_art = T_art.dot(e) * e
        return w * r * fn, T_art

    @ti.func
    def pair_exchange(self, kind, mean, j, w, e, own, Uj, sig_j, U_star, T_star, slip, second):
        """(dL, dU, de) of the pair: the velocity of its volume change and work (the contact
        velocity U*, or with continuity "average" the pair average (U_i + U_j)/2 where ``mean``:
        between two sample particles of one material (each layer of a target is one of its own);
        across an interface and at a wall U*, the contact's own: the wall's, or the free face's
        where it lets go),
        tangential part dropped where the contact slips; the weights of dU and de divided by the
        pair's normalisation (n_i + n_j)/2; two piston particles exchange nothing (the layer is
        rigid and prescribed: neighbouring columns at different velocities would otherwise shear
        each other and book it as piston work); the work split by :meth:`pair_work`."""
        U_pair = U_star
        if ti.static(self.cfg.continuity == "average"):
            if mean:
                U_pair = 0.5 * (own.U + Uj)
        dUr = U_pair - own.U
        if slip:
            dUr = dUr.dot(e) * e
        dL = w * dUr.outer_product(e)
        wc = w * 2.0 / (own.n + self.clamped_norm(j)) * ti.select(kind == PISTON_PAIR, 0.0, 1.0)
        return dL, wc * T_star, wc * self.pair_work(mean, T_star, dUr, e, own.sig, sig_j, second)

    @ti.func
    def pair_work(self, mean, T_star, dUr, e, sig_i, sig_j, second):
        """Side i's share of the pair's work: T*.dUr; with the pair-average velocity (``mean``),
        between first-order states, the heat exchange X = (sigma_j - sigma_i) e/2 . dUr
        capped where it would leave a side of a dissipating pair below zero heat
        (``riemann.heat_exchange_kept``; module docstring)."""
        work = T_star.dot(dUr)
        if ti.static(self.cfg.continuity == "average"):
            if mean and not second:
                own_work, nb_work = (sig_i @ e).dot(dUr), (sig_j @ e).dot(dUr)
                exch = 0.5 * (nb_work - own_work)
                kept = riemann.heat_exchange_kept(2.0 * work - own_work - nb_work, exch)
                work += kept - exch
        return work

    @ti.func
    def face_symmetric(self, sig):
        """The stress averaged with its mirror image in the driven face (the plane normal to the
        axis): the shear component on that plane removed, (sigma + M sigma M)/2 with M the
        reflection (2D: sigma_xy = 0)."""
        out = sig
        out[0, 1] = 0.0
        out[1, 0] = 0.0
        return out

    @ti.func
    def slip_wall_contact(self, e, Ui, Uj, sig_i, sig_j, Zi, Zj, Zti, Ztj, wall_i):
        """(u_n*, s_n*, u_t*, s_t*) of a contact between a sample particle s and the piston layer
        with piston_contact "slip" (2D): the tractions of the contact with s's own mirror image in
        the driven face, the plane normal to the axis moving with the piston (as a symmetry
        plane's images do): velocity reflected about the moving face (axis component
        2 v_piston - u_s), stress reflected (the shear on the face's plane negated), same
        impedances. riemann.contact_state with Z_i = Z_j then gives, with t the tangent,

            s_n* = e.sigma_sym.e + side Z   e_axis (v_piston - u_s,axis)
            s_t* = t.sigma_sym.e + side Z_t t_axis (v_piston - u_s,axis)

        (sigma_sym = :meth:`face_symmetric`, side = +1 when s is particle i, -1 when j): along the
        axis the face carries no shear, and nothing along it depends on the sample's motion along
        the face (a sliding face feels no drag); slanted pairs keep the stress's own deviatoric
        traction. The contact moves with the piston particle (whose column follows the face
        across the axis), so the books stay exact: its work is the piston's. A contact that would
        pull opens, as riemann.contact_state_wall's: no traction, the free face's velocity."""
        Us, sig_s, Z, Zt, side = Ui, sig_i, Zi, Zti, 1.0  # the sample side
        Uw = Uj
        if wall_i > 0.5:
            Us, sig_s, Z, Zt, side = Uj, sig_j, Zj, Ztj, -1.0
            Uw = Ui
        tv = ti.Vector([-e[1], e[0]])
        sym = self.face_symmetric(sig_s)
        dv_axis = Uw[self.axis] - Us[self.axis]
        sn = e.dot(sym @ e) + side * Z * e[self.axis] * dv_axis
        un = Uw.dot(e)
        st = ti.cast(0.0, self.real)
        if sn > 0.0:  # it would pull: the face is free there
            un = Us.dot(e) - e.dot(sig_s @ e) / Z * side
            sn = 0.0
        else:
            st = tv.dot(sym @ e) + side * Zt * tv[self.axis] * dv_axis
        return un, sn, Uw.dot(tv), st

    @ti.func
    def artificial_stress(self, sig):
        """The artificial stress R of a stress sigma (``tension``; zero when switched off)."""
        R = ti.Matrix.zero(self.real, self.dim, self.dim)
        if ti.static(self.cfg.artificial_stress):
            eps = self.eps_art[None]
            if ti.static(self.dim == 1):
                R[0, 0] = tension.artificial_stress_uniaxial(sig[0, 0], eps)
            else:
                # a positive principal stress exists only where the mean is positive or the
                # eigenvalues differ in sign (det < 0): the common compressed state skips the rest
                if sig[0, 0] + sig[1, 1] > 0.0 or sig[0, 0] * sig[1, 1] - sig[0, 1] * sig[0, 1] < 0.0:
                    rxx, ryy, rxy = tension.artificial_stress_plane(sig[0, 0], sig[1, 1], sig[0, 1], eps)
                    R = ti.Matrix([[rxx, rxy], [rxy, ryy]])
        return R

    @ti.func
    def corrected_gradient(self, A, B):
        """A B^-1: the velocity gradient sum corrected by B = sum_j V_j r_ij |W'_ij| e (x) e, which
        makes it exact for a linear velocity field on any particle arrangement (Randles &
        Libersky 1996; Bonet & Lok 1999). Where B is near singular (an isolated particle), the
        scalar normalisation tr(B)/dim is used instead."""
        out = A
        if ti.static(self.dim == 1):
            out = A / ti.max(B[0, 0], 1e-6)
        else:
            tr = B.trace()
            det = B.determinant()
            if det > 0.01 * tr * tr:
                out = A @ B.inverse()
            else:
                out = A * (self.dim / ti.max(tr, 1e-6))
        return out

    @ti.func
    def deviator_rate(self, i, L, D_tt):
        """Hooke's law with the Jaumann rate: dS/dt = 2G (eps_dot - tr(eps_dot) I/3) + W S - S W,
        eps_dot = (L + L^T)/2, W = (L - L^T)/2 (uniaxial strain in 1D, plane strain in 2D; in rz
        the trace takes the hoop rate D_tt too, and S_tt = -(S_rr + S_zz) follows from the
        others as plane strain's S_zz does: dS_tt/dt = 2G (D_tt - tr/3), unrotated by the
        in-plane spin)."""
        G = self.s.Zt[i] * self.s.Zt[i] / self.s.rho[i]
        out = ti.Vector.zero(self.real, self.s.n_S)
        if ti.static(self.dim == 1):
            out[0] = 4.0 / 3.0 * G * L[0, 0]
        else:
            S = self.s.S[i]
            tr = L[0, 0] + L[1, 1]
            if ti.static(self.rz):
                tr += D_tt
            rxx, ryy, rxy = strength_formulas.jaumann_rotation_plane(S[0], S[1], S[2], 0.5 * (L[0, 1] - L[1, 0]))
            out[0] = 2.0 * G * (L[0, 0] - tr / 3.0) + rxx
            out[1] = 2.0 * G * (L[1, 1] - tr / 3.0) + ryy
            out[2] = G * (L[0, 1] + L[1, 0]) + rxy
        return out

    # ---- integration -----------------------------------------------------------------------
    @ti.func
    def radial_return(self, i, S, eps_p):
        """(S, eps_p) after the von Mises radial return from the trial deviator S at the plastic
        strain eps_p the stage starts from: the yield strength Y = min(Y0 + H eps_p, Y_max)
        (``strength.hardened_yield``), the increment d eps_p = (sigma_e - Y)/(3 G + H) past it
        (``strength.plastic_strain_increment``), and S scaled to the hardened Y(eps_p + d eps_p)
        (with H = 0: Y0 itself, perfect plasticity)."""
        row = self.mat_str[self.s.mat[i]]
        se = ti.cast(0.0, self.real)
        if ti.static(self.dim == 1):
            se = strength_formulas.von_mises_uniaxial(S[0])
        else:
            se = strength_formulas.von_mises_plane(S[0], S[1], S[2])
        Y = strength_formulas.hardened_yield(eps_p, row[3], row[4], row[5])
        G = self.s.Zt[i] * self.s.Zt[i] / self.s.rho[i]
        eps_new = eps_p + strength_formulas.plastic_strain_increment(se, Y, G, row[4], row[5])
        return S * strength_formulas.yield_scale(se, strength_formulas.hardened_yield(eps_new, row[3], row[4], row[5])), eps_new

    @ti.kernel
    def copy_norm(self):
        for i in range(self.s.n_live[None]):
            self.s.kn[i] = self.s.kn_next[i]
            if ti.static(self.cfg.artificial_stress):
                self.s.kf[i] = self.s.kf_next[i]

    @ti.kernel
    def save_state(self):
        for i in range(self.s.n_live[None]):
            self.s.x_n[i] = self.s.x[i]
            self.s.U_n[i] = self.s.U[i]
            self.s.rho_n[i] = self.s.rho[i]
            self.s.e_n[i] = self.s.e[i]
            if ti.static(self.cfg.strength):
                self.s.S_n[i] = self.s.S[i]
                self.s.eps_p_n[i] = self.s.eps_p[i]

    @ti.kernel
    def advance(self, dt_: ti.f64, w_start: ti.f64, w_rate: ti.f64, kinetic: ti.i32):
        """One stage y = w_start y_n + (1 - w_start) y + w_rate dt f, with f the last rates
        (positions: f = U, the velocity now), ln(rho) so integrated (rho stays positive),
        w_start 0, 1/2 or 1, and the von Mises radial return after it; kinetic = 1 books the
        kinetic energy's change against the work at the rates' velocity (module docstring)."""
        dt = ti.cast(dt_, self.real)
        a = ti.cast(w_start, self.real)  # weight of the start-of-step state
        b = 1.0 - a
        c = ti.cast(w_rate, self.real) * dt
        for i in range(self.s.n_live[None]):
            x = a * self.s.x_n[i] + b * self.s.x[i] + c * self.s.U[i]
            if ti.static(self.periodic):
                L = self.period[None]
                x[0] -= L * ti.floor(x[0] / L)
            crossed = False
            if ti.static(self.rz):  # a ring cannot pass the axis: it comes back as its image would
                crossed = x[0] < 0.0
                x[0] = ti.abs(x[0])
            self.s.x[i] = x
            self.s.kn[i] = self.s.kn_next[i]
            if ti.static(self.cfg.artificial_stress):
                self.s.kf[i] = self.s.kf_next[i]
            if self.s.drive[i] < 0:  # piston particles: prescribed velocity, state frozen
                U_rates = self.s.U[i]  # the velocity the rates were evaluated at
                U_new = a * self.s.U_n[i] + b * U_rates + c * self.s.dU[i]
                if ti.static(self.rz):
                    if crossed:
                        U_new[0] = -U_new[0]
                self.s.U[i] = U_new
                # rho_n^a rho^b e^(-c theta_dot), written so that theta_dot = 0 leaves rho bit for
                # bit unchanged
                r = self.s.rho[i]
                if a == 1.0:
                    r = self.s.rho_n[i]
                elif a > 0.0:
                    r = ti.sqrt(self.s.rho_n[i] * r)
                self.s.rho[i] = r * ti.exp(-c * self.s.theta_dot[i])
                e = a * self.s.e_n[i] + b * self.s.e[i] + c * self.s.de[i]
                if kinetic:
                    # the work was booked at U_rates, the kinetic energy changes by m dU.(U_n + U)/2
                    # over the stage: their difference goes into e, so total energy is conserved
                    e += c * self.s.dU[i].dot(U_rates - self.s.U_n[i] - 0.5 * c * self.s.dU[i])
                self.s.e[i] = e
                if ti.static(self.cfg.strength):
                    S = a * self.s.S_n[i] + b * self.s.S[i] + c * self.s.dS[i]
                    if ti.static(self.cfg.spall):
                        S *= ti.cast(self.s.failed[i] == 0, self.real)  # a failed particle has no deviator
                    S, eps_p = self.radial_return(i, S, a * self.s.eps_p_n[i] + b * self.s.eps_p[i])
                    self.s.S[i] = S
                    self.s.eps_p[i] = eps_p

    # ---- bookkeeping ------------------------------------------------------------------------
    @ti.kernel
    def _piston_load(self, n_drive: ti.i32):
        """Force on the piston particles 0..n_drive-1 from the sample (sum m a, the accelerations
        they would have if free) and the power the sample takes from them, less its sign:
        sum m (a.U + de). A wall's pairs book their work at the contact velocity U*, and a wall's
        own de, -T*.(U* - U)/m per pair (the rates a frozen wall is not advanced by), is the part
        of that work its own velocity U misses: where the contact does not move with the wall (a
        pressure drive's, or a free-slip face's tangential motion). A serial sum, so reproducible."""
        self.sum_real[None] = 0.0
        self.sum_vec[None] = ti.Vector.zero(ti.f64, self.dim)
        ti.loop_config(serialize=True)
        for i in range(n_drive):
            if self.s.drive[i] >= 0:
                f = ti.cast(self.s.mass[i] * self.s.dU[i], ti.f64)
                self.sum_vec[None] += f
                self.sum_real[None] += f.dot(ti.cast(self.s.U[i], ti.f64)) + ti.cast(self.s.mass[i] * self.s.de[i], ti.f64)

    @ti.kernel
    def _totals(self):
        """sum m (e + U^2/2) over all particles' internal energy plus free particles' kinetic
        energy (sum_real), and sum m U over free particles (sum_vec)."""
        self.sum_real[None] = 0.0
        self.sum_vec[None] = ti.Vector.zero(ti.f64, self.dim)
        ti.loop_config(serialize=True)
        for i in range(self.s.n_live[None]):
            m = ti.cast(self.s.mass[i], ti.f64)
            U = ti.cast(self.s.U[i], ti.f64)
            en = m * ti.cast(self.s.e[i], ti.f64)
            if self.s.drive[i] < 0:
                en += 0.5 * m * U.dot(U)
                self.sum_vec[None] += m * U
            self.sum_real[None] += en

    # ---- the solver's face: what the host calls, values returned -----------------------------
    def destroy(self) -> None:
        """Free the solver's, its grid's and its particle state's fields."""
        self.fields.destroy()
        self.grid.destroy()
        self.s.destroy()

    def check_state(self) -> tuple[int, int]:
        """EoS state, shear modulus and CFL step of every particle, with the loop guard's checks
        (the energy floor is that of the fastest motion measured by the last :meth:`rates_at`;
        0 before the first). Returns (status bits: BAD_STATE, CELL_TOO_SMALL; a bad particle's
        index or -1)."""
        self._prepare()
        return int(self.status[None]), int(self.bad_particle[None])

    def rates_at(self, t_ns: float, skip_at_rest: bool) -> None:
        """After :meth:`check_state`: the piston's velocities at t_ns, the motion measure, then the
        rates of every particle (those at rest left out when ``skip_at_rest``)."""
        self._apply_drive(t_ns)
        self._measure_motion()
        if self.second:
            self._gather(int(skip_at_rest), True)
        self._gather(int(skip_at_rest), False)

    def measure_motion(self) -> None:
        """The fastest motion of the current state (the energy floor's scale), as a rates
        evaluation measures it: for a state just loaded from a checkpoint."""
        self._measure_motion()

    def dt_cfl_ns(self) -> float:
        """The CFL time step of the last :meth:`check_state` (ns)."""
        return float(self.dt_min[None])

    def max_spacing_um(self) -> float:
        """The largest particle spacing D of the last :meth:`check_state` (um)."""
        return float(self.D_max[None])

    def energy_floor_MJkg(self) -> float:
        """The loop guard's energy floor now (:func:`energy_floor` of the last motion measure)."""
        return float(energy_floor(float(self.u2_max[None])))

    def active_cut_um(self) -> float:
        """The edge of the region the waves have reached along the shock axis (um), from the last
        :meth:`rates_at`."""
        return float(self.active_cut[None])

    def piston_load(self, n_drive: int) -> tuple[float, np.ndarray]:
        """(power, force) the sample exerts on the piston particles 0..n_drive-1: sum m a.U and
        sum m a (the accelerations they would have if free), summed serially (reproducible)."""
        self._piston_load(n_drive)
        return float(self.sum_real[None]), np.asarray(self.sum_vec[None].to_numpy(), dtype=np.float64)

    def totals(self) -> tuple[float, np.ndarray]:
        """(energy, momentum): sum m e over all particles + sum m U^2/2 over free ones, and
        sum m U over free ones (serial sums)."""
        self._totals()
        return float(self.sum_real[None]), np.asarray(self.sum_vec[None].to_numpy(), dtype=np.float64)
