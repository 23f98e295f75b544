"""The acoustic contact Riemann problem of contact SPH (Parshikov & Medin, JCP 180, 358 (2002)).

Two particles i (left) and j (right) meet on a contact whose normal e points from i to j. With
normal velocities u = U.e, normal stresses s = e.sigma.e (tension positive) and impedances Z, the
linearised (acoustic) Riemann solution is

    U* = (Z_i u_i + Z_j u_j + (s_j - s_i)) / (Z_i + Z_j)
    s* = (Z_j s_i + Z_i s_j + Z_i Z_j (u_j - u_i)) / (Z_i + Z_j)

(PHYSICS.md section 2). In the hydrodynamic limit s = -P this is
P* = (Z_i P_j + Z_j P_i - Z_i Z_j (u_j - u_i)) / (Z_i + Z_j). The same formula solves the
tangential problem with the shear traction t.sigma.e and the shear impedance.
"""

from __future__ import annotations

from . import ops


def contact_state(u_i, u_j, s_i, s_j, Z_i, Z_j):
    """(U*, s*): the contact velocity and traction of the acoustic Riemann problem above."""
    inv = 1.0 / (Z_i + Z_j)
    u_star = (Z_i * u_i + Z_j * u_j + (s_j - s_i)) * inv
    s_star = (Z_j * s_i + Z_i * s_j + Z_i * Z_j * (u_j - u_i)) * inv
    return u_star, s_star


def contact_state_wall(u_i, u_j, s_i, s_j, Z_i, Z_j, wall_i, wall_j, traction: bool = False, s_wall=0.0,
                       normal: bool = True):
    """contact_state where one side is a piston particle (wall_* > 0.5).

    A velocity wall (traction=False) has infinite impedance: the limit Z_j -> inf gives
    U* = u_j, s* = s_i + Z_i (u_j - u_i): the piston imposes its velocity and supplies whatever
    compression the sample needs; it cannot pull (an ablator plasma does not hold a solid in
    tension): where s* would be tensile the contact opens, s* = 0 and U* = u_i - s_i/Z_i. A traction wall (traction=True, a pressure drive) imposes
    s* = s_wall and the contact moves as the sample's characteristic says:
    U* = u_i + (s_wall - s_i)/Z_i (a gas pushing on the face never pulls on it). Symmetrically
    when i is the wall. Two free (or two wall) particles get the ordinary contact state.
    normal=False: the tangential problem (shear traction has no sign to clamp).
    """
    u_free, s_free = contact_state(u_i, u_j, s_i, s_j, Z_i, Z_j)
    only_j = (wall_j > 0.5) & (wall_i < 0.5)
    only_i = (wall_i > 0.5) & (wall_j < 0.5)
    if traction:
        u_j_side = u_i + (s_wall - s_i) / Z_i
        u_i_side = u_j - (s_wall - s_j) / Z_j
        s_j_side = s_wall + 0.0 * s_i
        s_i_side = s_wall + 0.0 * s_j
    else:
        s_j_side = s_i + Z_i * (u_j - u_i)
        s_i_side = s_j + Z_j * (u_j - u_i)
        u_j_side = u_j + 0.0 * u_i
        u_i_side = u_i + 0.0 * u_j
        if normal:  # a wall that would pull on the sample lets go: the contact is a free surface then
            u_j_side = ops.where(s_j_side > 0.0, u_i - s_i / Z_i, u_j_side)
            u_i_side = ops.where(s_i_side > 0.0, u_j + s_j / Z_j, u_i_side)
            s_j_side = ops.where(s_j_side > 0.0, 0.0 * s_i, s_j_side)
            s_i_side = ops.where(s_i_side > 0.0, 0.0 * s_j, s_i_side)
    u_star = ops.where(only_j, u_j_side, ops.where(only_i, u_i_side, u_free))
    s_star = ops.where(only_j, s_j_side, ops.where(only_i, s_i_side, s_free))
    return u_star, s_star


def minmod(a, b):
    """The smaller in size of a and b where they agree in sign, else 0 (Roe 1986; van Leer 1979)."""
    smaller = ops.where(ops.absolute(a) < ops.absolute(b), a, b)
    return ops.where(a * b > 0.0, smaller, 0.0 * a)


def characteristic_states(u_i, u_j, s_i, s_j, Z_i, Z_j, du_i, du_j, ds_i, ds_j):
    """(s_i+, s_j+): second-order contact states, as the tractions that, with the particles' own
    velocities u_i, u_j, give :func:`contact_state` the extrapolated characteristics.

    The contact solve takes from side i only its outgoing characteristic w_i = s - Z_i u
    (s* - Z_i u* = w_i) and from j only w_j = s + Z_j u (s* + Z_j u* = w_j). Each is extrapolated
    from its own particle half the pair's separation with its gradient (du_*, ds_*: the changes of
    u and s over the separation x_j - x_i), limited by :func:`minmod` against its change between
    the two particles: a MUSCL reconstruction of the characteristic variables, the
    upwind one on each side (van Leer 1979; characteristic limiting as in Godunov codes for
    systems, and the pair form of Godunov SPH, Inutsuka, JCP 179, 238 (2002)). For linear
    acoustics this is a scalar MUSCL scheme on each of the two waves (no new extremum); each
    side's state lies between its characteristic's values at the two particles. Then
    s_i+ = w_i+ + Z_i u_i and s_j+ = w_j+ - Z_j u_j. Swapping i and j (and reversing the
    separation, so u and its slopes change sign) swaps the two states: the contact state stays
    antisymmetric, bit for bit."""
    du, ds = u_j - u_i, s_j - s_i
    s_i_plus = s_i + 0.5 * minmod(ds_i - Z_i * du_i, ds - Z_i * du)
    s_j_plus = s_j - 0.5 * minmod(ds_j + Z_j * du_j, ds + Z_j * du)
    return s_i_plus, s_j_plus


def heat_exchange_kept(diss, exch):
    """beta X: the part of the pair-average split's heat exchange X that a pair keeps.

    With the pair-average velocity both sides of a pair book the work T*.dU (dU = (U_j - U_i)/2
    per side), so side i's heat, beyond its own stress's work sigma_i e.dU, is H_i = D/2 + X and
    side j's is D/2 - X, where D = (2 T* - (sigma_i + sigma_j) e).dU is the pair's dissipation and
    X = ((sigma_j - sigma_i) e / 2).dU the exchange: heat moves from the more compressed side to
    the other while the pair closes (in a shock, the shock heating of the particle being
    compressed; in a simple wave of equal impedances D/2 = |X| exactly, so the side behind gets
    none). Sides that book H = D/2 +- beta X keep the pair's sum D for any beta, so total energy
    stays conserved.

    beta = 1 (the even split) except where the pair heats (D >= 0) and the exchange would leave
    the giving side below zero (|X| > D/2); there beta = D / (2 |X|), so beta X = sign(X) D/2: the
    giving side ends at zero heat and the other takes D. A pair that dissipates cools neither of
    its particles: the limit of Owen's compatible energy (Int. J. Numer. Meth. Fluids 75, 749
    (2014)), which shares a pair's work so that no particle's thermal energy is driven against
    the pair's heating. A pair that cools (D < 0, where the impedances differ across a strong
    shock) keeps the even split, which is what heats the particle being shocked there
    (docs/tension.md)."""
    capped = (diss >= 0.0) & (2.0 * ops.absolute(exch) > diss)
    return ops.where(capped, ops.where(exch > 0.0, 0.5 * diss, -0.5 * diss), exch)
