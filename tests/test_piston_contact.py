"""The sample's contact with the piston layer along the driven face (issue 16): "stick" holds the
face, "slip" lets it slide with no shear traction, its columns following the face across the axis
(tishock.kernels.sph, docs/tension.md)."""

import numpy as np
import pytest

from tishock import materials as M
from tishock.particles import ParticleSet
from tishock.scenarios import diamond
from tishock.simulation import PistonDrive, Simulation, SolverOptions

DIAMOND = M.get("diamond")
D_UM = 0.5
NX, NY, ROWS = 8, 12, 4
U_SLIDE_KMS = 0.3


def sliding_block(piston_contact: str) -> Simulation:
    """A diamond block (strength on, at rest in its own frame) sliding along x at U_SLIDE_KMS over
    a piston layer that stands still along the axis, periodic along x."""
    rho0, e0 = DIAMOND.rho0, DIAMOND.eos.e_ref
    piston = ParticleSet.lattice(2, [0.0, -ROWS * D_UM], [NX, ROWS], D_UM, rho0, e0, drive="column")
    sample = ParticleSet.lattice(2, [0.0, 0.0], [NX, NY], D_UM, rho0, e0, U_kms=[U_SLIDE_KMS, 0.0])
    drive = PistonDrive(values=np.zeros((NX, 2)), probe=tuple(NX * ROWS + np.arange(NX) * NY))
    return Simulation(ParticleSet.concat(piston, sample), [DIAMOND.with_spall(None)], drive,
                      SolverOptions(piston_contact=piston_contact), periodic_x_um=NX * D_UM)


def slide(piston_contact: str, t_ns: float = 0.1) -> dict:
    sim = sliding_block(piston_contact)
    while sim.t_ns < t_ns:
        sim.step()
    f = sim.fields()
    sample = f["drive"] < 0
    return dict(U=f["U"][sample], S=f["S"][sample], piston_U=f["U"][~sample])


def test_a_sliding_face_keeps_its_motion_on_a_slip_contact(f64):
    """Exact: a block translating along a frictionless face stays a rigid translation (no relative
    motion anywhere, so no rate at all); its piston columns move with it."""
    s = slide("slip")
    assert np.max(np.abs(s["U"][:, 0] - U_SLIDE_KMS)) < 1e-12
    assert np.max(np.abs(s["U"][:, 1])) < 1e-12
    assert np.max(np.abs(s["S"])) < 1e-9
    np.testing.assert_allclose(s["piston_U"][:, 0], U_SLIDE_KMS, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s["piston_U"][:, 1], 0.0, rtol=0, atol=1e-12)


def test_a_stick_contact_drags_the_face(f64):
    """The same block on a no-slip contact: the piston holds the face, which slows and shears."""
    s = slide("stick")
    face = s["U"][::NY]  # the first row of each column (sample x-major)
    assert np.all(face[:, 0] < 0.9 * U_SLIDE_KMS), face[:, 0]
    assert np.max(np.abs(s["S"][::NY, 2])) > 1.0  # GPa of shear in the face row


def sheared_block_x_momentum(piston_contact: str, t_ns: float = 0.4) -> tuple[float, float]:
    """(initial, final) x-momentum of the sample: its upper half slides along x over its lower
    half, which rests on the piston layer; the shear wave reaches the face after ~0.24 ns."""
    rho0, e0 = DIAMOND.rho0, DIAMOND.eos.e_ref
    piston = ParticleSet.lattice(2, [0.0, -ROWS * D_UM], [NX, ROWS], D_UM, rho0, e0, drive="column")
    sample = ParticleSet.lattice(2, [0.0, 0.0], [NX, NY], D_UM, rho0, e0)
    sample.U[sample.x[:, 1] > 0.5 * NY * D_UM, 0] = U_SLIDE_KMS
    drive = PistonDrive(values=np.zeros((NX, 2)), probe=tuple(NX * ROWS + np.arange(NX) * NY))
    sim = Simulation(ParticleSet.concat(piston, sample), [DIAMOND.with_spall(None)], drive,
                     SolverOptions(piston_contact=piston_contact), periodic_x_um=NX * D_UM)

    def p_x():
        f = sim.fields()
        free = f["drive"] < 0
        return float(np.sum(f["mass"][free] * f["U"][free, 0]))

    p0 = p_x()
    while sim.t_ns < t_ns:
        sim.step()
    return p0, p_x()


def test_a_slip_face_carries_no_shear(f64):
    """Free slip: the contact with the face's mirror image carries no shear on the face and no
    drag from motion along it, so the piston exerts no force along the face and the sample keeps
    its x-momentum while its shear wave reflects there; a stick face holds the shear and takes
    momentum out. Measured at 0.4 ns: slip -3.2e-8 (what is left is the particle layer's
    corrugation, felt by the rows that have slid over the face row and its columns), stick -0.48
    (of the initial momentum)."""
    p0, p1 = sheared_block_x_momentum("slip")
    assert abs(p1 - p0) < 1e-6 * abs(p0), (p0, p1)
    p0, p1 = sheared_block_x_momentum("stick")
    assert abs(p1 - p0) > 0.1 * abs(p0), (p0, p1)


def test_slip_needs_the_face_particles():
    with pytest.raises(ValueError, match="piston_contact='slip' needs PistonDrive.probe"):
        rho0, e0 = DIAMOND.rho0, DIAMOND.eos.e_ref
        piston = ParticleSet.lattice(2, [0.0, -ROWS * D_UM], [NX, ROWS], D_UM, rho0, e0, drive="column")
        sample = ParticleSet.lattice(2, [0.0, 0.0], [NX, NY], D_UM, rho0, e0)
        Simulation(ParticleSet.concat(piston, sample), [DIAMOND], PistonDrive(values=np.zeros((NX, 2))),
                   SolverOptions(piston_contact="slip"), periodic_x_um=NX * D_UM)


def test_piston_contact_is_checked():
    with pytest.raises(ValueError, match="piston_contact='glue' is not allowed"):
        SolverOptions(piston_contact="glue")
    with pytest.raises(ValueError, match="piston_contact"):
        diamond.DiamondScene(dim=2, piston_contact="glue")


def test_the_diamond_slab_columns_follow_their_face_particles(f64):
    """The 2D scene names each piston column's face particle (the lowest sample particle above
    it), and with "slip" every particle of the column moves across the axis with it: it takes
    the face's velocity at each rates evaluation, so it is displaced as the face is, to the time
    step's error."""
    D = 4.0
    sim = diamond.setup(dim=2, intensity_W_cm2=7e12, D_um=D, t_end_ns=4.0, piston_contact="slip")
    f0 = sim.fields()
    while sim.t_ns < 4.0:
        sim.step()
    f = sim.fields()
    sample = f0["drive"] < 0
    face = sample & (f0["x"][:, 1] == np.min(f0["x"][sample, 1]))
    column = (f0["x"][:, 0] // D).astype(int)
    shift = f["x"][:, 0] - f0["x"][:, 0]
    face_shift = dict(zip(column[face], shift[face]))
    assert len(face_shift) == sim.drive.values.shape[0]
    piston = np.flatnonzero(~sample)
    lag = np.array([shift[i] - face_shift[column[i]] for i in piston])
    print(f"largest face shift {max(abs(v) for v in face_shift.values()):.3f} um, piston lag {np.max(np.abs(lag)):.2e} um")
    assert max(abs(v) for v in face_shift.values()) > 0.05 * D  # the spot's edge pushes the face sideways
    assert np.max(np.abs(lag)) < 1e-3 * D
