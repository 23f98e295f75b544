"""The ablator scene: a polystyrene ablator on diamond, driven at its free face by the ablation
pressure of the laser (the reduced stand-in for the paper's MULTI runs, PHYSICS.md section 4).

Geometry along the axis: the driven face of the ablator at y = -ablator_um, the ablator-diamond
interface at y = 0 (the paper's coordinates), diamond from 0 to diamond_um. Below the ablator a
layer of piston particles applies the pressure P(t) of :class:`AblationPressure`. Both
materials are hydrodynamic (MULTI has no strength either); the ablator has a pressure floor of 0:
released from ~200 GPa into vacuum it is a hot expanding plasma, and the tension branch of its
linear Us-up EoS otherwise pulls the expanding particles into each other (seen while building
this: particle interpenetration at the end of the pulse). The scene runs the "contact" continuity
(see tishock.kernels.sph): the violent drive of the free face needs its consistency.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from tishock import materials as mat_lib
from tishock.ablator import lindl_pressure_GPa
from tishock.particles import ParticleSet
from tishock.simulation import PistonDrive, Simulation, SolverOptions


@dataclass(frozen=True)
class AblationPressure:
    """P(t) = calibration x P_Lindl(I) x g(t) on the ablator's free face.

    g rises linearly from 0 to 1 over rise_ns, declines linearly by `decline` (a fraction) up to
    the end of the pulse at pulse_ns, then falls linearly to 0 over fall_ns. P_Lindl is the
    ablation-pressure scaling of Lindl, Phys. Plasmas 2, 3933 (1995) (tishock.ablator).
    """

    calibration: float = 0.6  # calibrated: see tishock.commands.ablator
    rise_ns: float = 0.3
    decline: float = 0.5
    pulse_ns: float = 5.0
    fall_ns: float = 0.3
    wavelength_um: float = 0.51
    A_over_2Z: float = 0.93

    def __post_init__(self):
        for name in ("calibration", "rise_ns", "pulse_ns", "fall_ns", "wavelength_um", "A_over_2Z"):
            if not getattr(self, name) > 0:
                raise ValueError(f"AblationPressure.{name}={getattr(self, name)!r} is not allowed; it must be > 0")
        if not (0.0 <= self.decline < 1.0):
            raise ValueError(f"AblationPressure.decline={self.decline!r} is not allowed; it must lie in [0, 1)")
        if self.rise_ns >= self.pulse_ns:
            raise ValueError(f"AblationPressure.rise_ns={self.rise_ns} must be shorter than pulse_ns={self.pulse_ns}")

    def shape(self, t_ns):
        t = np.asarray(t_ns, dtype=np.float64)
        rise = np.clip(t / self.rise_ns, 0.0, 1.0)
        hold = 1.0 - self.decline * np.clip((t - self.rise_ns) / (self.pulse_ns - self.rise_ns), 0.0, 1.0)
        fall = np.clip(1.0 - (t - self.pulse_ns) / self.fall_ns, 0.0, 1.0)
        return rise * hold * fall

    def pressure_GPa(self, t_ns, I_W_cm2: float):
        peak = self.calibration * lindl_pressure_GPa(I_W_cm2, self.wavelength_um, self.A_over_2Z)
        return peak * self.shape(t_ns)

    def as_dict(self) -> dict:
        return asdict(self)


def setup(I_W_cm2: float, pressure: AblationPressure = AblationPressure(), ablator_um: float = 25.0,
          diamond_um: float = 150.0, D_ablator_um: float = 0.1, D_diamond_um: float = 0.2,
          t_end_ns: float = 12.0, options: SolverOptions = SolverOptions(continuity="contact", integrator="heun"),
          n_piston_rows: int = 10) -> Simulation:
    """The ablator on diamond at peak intensity I_W_cm2, ready to run to t_end_ns (with the
    integrator the shipped profile table was generated with, Heun, so that it reproduces)."""
    if not I_W_cm2 > 0:
        raise ValueError(f"I_W_cm2={I_W_cm2!r} is not allowed; it must be > 0")
    for name, v in (("ablator_um", ablator_um), ("diamond_um", diamond_um), ("D_ablator_um", D_ablator_um),
                    ("D_diamond_um", D_diamond_um), ("t_end_ns", t_end_ns)):
        if not v > 0:
            raise ValueError(f"{name}={v!r} is not allowed; it must be > 0")
    ch = replace(mat_lib.get("polystyrene"), P_min_GPa=0.0)  # the released ablator cavitates, never pulls
    dia = mat_lib.get("diamond").with_strength(None)
    n_ch = int(round(ablator_um / D_ablator_um))
    n_dia = int(round(diamond_um / D_diamond_um))
    layer = ParticleSet.lattice(1, [-ablator_um - n_piston_rows * D_ablator_um], [n_piston_rows], D_ablator_um,
                                ch.rho0, ch.eos.e_ref, mat=0, drive=0)
    ablator = ParticleSet.lattice(1, [-ablator_um], [n_ch], D_ablator_um, ch.rho0, ch.eos.e_ref, mat=0)
    sample = ParticleSet.lattice(1, [0.0], [n_dia], D_diamond_um, dia.rho0, dia.eos.e_ref, mat=1)
    t = np.arange(0.0, t_end_ns + 0.01, 0.01)
    drive = PistonDrive(values=pressure.pressure_GPa(t, I_W_cm2)[None, :], t0_ns=0.0, dt_ns=0.01,
                        mode="pressure", probe=(n_piston_rows,))  # the first ablator particle
    return Simulation(ParticleSet.concat(layer, ablator, sample), [ch, dia], drive, options, name="ablator")


def interface_pair(sim: Simulation) -> tuple[int, int]:
    """Stored indices of the two particles that meet at the ablator-diamond interface: the last
    ablator particle and the first diamond particle (a Lagrangian pair: found once)."""
    f = sim.fields()
    y, mat = f["x"][:, 0], f["mat"]
    ch = np.flatnonzero((f["drive"] < 0) & (mat == 0))
    dia = np.flatnonzero(mat == 1)
    return int(ch[np.argmax(y[ch])]), int(dia[np.argmin(y[dia])])


def pair_velocity_kms(sim: Simulation, pair: tuple[int, int]) -> float:
    """The interface velocity: the mean velocity of the interface pair."""
    U = sim.state.download(["U"])["U"]
    return float(0.5 * (U[pair[0], 0] + U[pair[1], 0]))
