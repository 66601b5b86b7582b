"""Force and moment terms of UBET per unit span, one small function per term (paper section 2.2).

Arrays broadcast as (n_span, n_time): span quantities (r, c, x_f) are column vectors, time
quantities (psi rates, stroke sign) row vectors. The array namespace comes from the arguments
(:func:`ubet.backend.namespace`), so every function runs on NumPy, torch and PyTensor.

Wing-frame components: ``zeta`` along the flapping axis (up), ``eta`` in the stroke plane normal
to the feather axis, moments ``M_xi`` about the feather axis (positive about +xi). The section
normal is ``n = sin(theta_r) e_eta - cos(theta_r) e_zeta``; a force F whose line of action crosses
the chord a distance ``d`` behind the feather axis has ``M_xi = d (F . n)``. The sine and cosine
of theta_r are computed once by the caller and passed in as ``sin_r``, ``cos_r``.
"""

from __future__ import annotations

import numpy as np

from .backend import NUMPY, ConvergenceError, _newton_bisect, namespace, solve_root
from .coefficients import (
    Coefficients,
    is_zero,
    lift_drag,
    pitching_coefficient,
    rotational_coefficient,
)
from .errors import CoefficientError
from .frames import geometric_aoa  # noqa: F401  (re-exported: the frames own the stroke signs)

__all__ = [
    "geometric_aoa",
    "induced_velocity_factor",
    "induced_angle",
    "translational_force",
    "translational_moment",
    "chord_point_motion",
    "translational_at_point",
    "added_mass_acceleration",
    "added_mass_force",
    "added_mass_pitch_chordwise",
    "along_chord",
    "rotational_force",
    "rotational_drag",
    "spanwise_drag",
    "spanwise_outflow",
    "normal_force_moment",
]


def induced_velocity_factor(chord, r, flapping_amplitude):
    """k = c / (4 Psi_F r) [-], the factor of Eq. (1)."""
    return chord / (4.0 * flapping_amplitude * r)


def _induced_residual(phi, theta, k, *lift_drag_params):
    """Eq. (1) with Eq. (2) substituted, in the induced angle phi = atan(V_i / V_T).

    Multiplying Eq. (1) by cos^2(phi) gives ``k (C_L cos phi - C_D sin phi) - sin^2 phi = 0``;
    ``sin^2`` is written ``sin |sin|`` so that a section with negative lift gets an upwash rather
    than no root (for V_i >= 0 this is Eq. (1) exactly). Scaled by 1/(1+k) so that it stays O(1)
    near the root, where k -> infinity. Returns the residual and its derivative in phi.
    """
    xp = namespace(phi, theta, k, *lift_drag_params)
    cl, cd, dcl, dcd = lift_drag(theta - phi, *lift_drag_params, xp=xp)
    s, c = xp.sin(phi), xp.cos(phi)
    a = xp.abs(s)
    g = (k * (cl * c - cd * s) - s * a) / (1.0 + k)
    dg = (k * ((dcd - cl) * s - (dcl + cd) * c) - 2.0 * a * c) / (1.0 + k)
    return g, dg


def induced_angle(theta, k, co: Coefficients, tol=1e-10):
    """Induced angle phi = atan(V_i / V_T) [rad] from the coupled Eqs. (1)-(2), per element and
    time step; ``theta`` geometric angle of attack [rad], ``k`` from
    :func:`induced_velocity_factor`.

    The ratio V_i / V_T depends on theta and k only, not on V_T, so it stays finite at stroke
    reversal where V_T -> 0 (and V_i = V_T tan phi -> 0). The root is bracketed in (-pi/2, pi/2)
    when C_D > -1/k at theta -+ 90 deg (true for any positive C_D); the Newton solve stops when
    its last step is below ``tol`` [rad] everywhere.
    """
    params = co.lift_drag_params()
    lo, hi = -0.5 * np.pi, 0.5 * np.pi

    def solver(theta, k, *params):
        return _solve_induced(theta, k, params, tol)

    return solve_root(_induced_residual, lo, hi, solver, (theta, k, *params))


def _solve_induced(theta, k, params, tol):
    """Numerical root of Eq. (1)-(2) on NumPy arrays or torch tensors (no gradients)."""
    xp = namespace(theta, k, *params)
    theta = theta + 0.0 * k
    if bool((k <= 0).any()):  # no chord (a root cut-out): no lift, no induced velocity
        has = k > 0
        phi = _solve_induced(theta, xp.where(has, k, 1.0 + 0.0 * k), params, tol)
        return xp.where(has + 0.0 * theta > 0, phi, 0.0 * phi)
    _check_bracket(theta, k, params, xp)
    x = _tabulated_guess(theta, k, params, xp)
    for _ in range(2):  # the guess is good to ~1e-5 rad: two Newton steps give ~1e-18
        g, dg = _induced_residual(x, theta, k, *params)
        step = g / dg
        x = x - step
        if float(xp.abs(step).max()) < tol:
            break
    idx = xp.flatnonzero(~(xp.abs(step) < tol))  # also catches NaN
    if idx.shape[0]:
        # rare: elements whose tabulated guess was not close enough; safeguarded Newton there
        kf = (k + 0.0 * theta).reshape(-1)
        try:
            xr = _newton_bisect(
                _induced_residual,
                -0.5 * np.pi,
                0.5 * np.pi,
                xp.clip(x.reshape(-1)[idx], -1.5, 1.5),
                (theta.reshape(-1)[idx], kf[idx], *params),
                tol,
                200,
            )
        except ConvergenceError as err:
            raise ConvergenceError(f"induced-velocity equation (1)-(2): {err}") from None
        x = x.reshape(-1)
        x[idx] = xr
        x = x.reshape(theta.shape)
    return x


def _check_bracket(theta, k, params, xp):
    """g(-pi/2) > 0 > g(pi/2) needs k C_D(theta +- pi/2) + 1 > 0; always true if min C_D > 0."""
    cd0, cd1, harmonics = params[4], params[5], params[8:]
    if float(cd0) - abs(float(cd1)) - sum(abs(float(h)) for h in harmonics[4:]) > 0:
        return
    _, cd_lo, _, _ = lift_drag(theta + 0.5 * np.pi, *params, xp=xp, derivatives=False)
    _, cd_hi, _, _ = lift_drag(theta - 0.5 * np.pi, *params, xp=xp, derivatives=False)
    bad = (k * cd_lo + 1.0 <= 0) | (k * cd_hi + 1.0 <= 0)
    if bool(bad.any()):
        th = float(theta[bad].reshape(-1)[0])
        raise CoefficientError(
            "the induced-velocity equation (1)-(2) has no root: C_D(alpha) must be positive for "
            f"alpha in [theta - 90 deg, theta + 90 deg], and it is not near theta = "
            f"{np.degrees(th):.1f} deg. For the Dickinson drag curve choose cd0 > |cd1|"
        )


def _tabulated_guess(theta, k, params, xp, n_grid=65):
    """Starting values for the Newton solve, accurate to about 1e-5 rad.

    For each span element k is constant in time and the root a smooth function of theta, so the
    root is solved (safeguarded, with NumPy) on a grid of theta per element and interpolated by
    cubic Hermite polynomials with the exact slope d phi / d theta = -g_theta / g_phi.
    Falls back to the small-angle root of Eq. (1) when k varies in time or the grid is not
    smaller than the data.
    """
    if k.shape[-1] != 1 or theta.shape[-1] <= 2 * n_grid:
        cl, cd, _, _ = lift_drag(theta, *params, xp=xp, derivatives=False)
        return _small_angle_root(k, cl, cd, xp)
    to_np = (lambda a: a.detach().cpu().numpy()) if xp.name == "torch" else np.asarray
    t_lo, t_hi = float(theta.min()), float(theta.max()) + 1e-9
    h = (t_hi - t_lo) / (n_grid - 1)
    p = [float(v) for v in params]
    kg = to_np(k) + np.zeros((1, n_grid))
    grid = np.linspace(t_lo, t_hi, n_grid)[None, :] + 0.0 * kg
    cl, cd, _, _ = lift_drag(grid, *p, xp=NUMPY, derivatives=False)
    phi = _newton_bisect(
        _induced_residual,
        -0.5 * np.pi,
        0.5 * np.pi,
        _small_angle_root(kg, cl, cd, NUMPY),
        (grid, kg, *p),
        1e-9,
        200,
    )
    cl, cd, dcl, dcd = lift_drag(grid - phi, *p, xp=NUMPY)
    g_theta = kg * (dcl * np.cos(phi) - dcd * np.sin(phi)) / (1.0 + kg)
    _, g_phi = _induced_residual(phi, grid, kg, *p)
    slope = -g_theta / g_phi * h
    if xp.name == "torch":
        import torch

        phi, slope = torch.from_numpy(phi), torch.from_numpy(slope)
    u = (theta - t_lo) * (1.0 / h)
    i = xp.clip(xp.floor(u), 0, n_grid - 2)
    w = u - i
    i = xp.to_int(i)
    j = i + 1
    w2 = w * w
    v = 1.0 - w
    return v * v * (
        (1.0 + 2.0 * w) * xp.take_along_axis(phi, i, -1) + w * xp.take_along_axis(slope, i, -1)
    ) + w2 * (
        (3.0 - 2.0 * w) * xp.take_along_axis(phi, j, -1) - v * xp.take_along_axis(slope, j, -1)
    )


def _small_angle_root(k, cl, cd, xp):
    """Root of Eq. (1) with cos(phi) = 1 and the coefficients frozen at alpha = theta."""
    kcd = xp.where(cd > 0, k * cd, 0.0 * cd)
    s0 = 2.0 * k * cl / (kcd + xp.sqrt(kcd**2 + 4.0 * k * xp.abs(cl)) + 1e-300)
    return xp.arcsin(xp.clip(s0, -0.9, 0.9))


def translational_force(phi, theta, v_t, stroke, chord, rho, co: Coefficients):
    """Eqs. (3)-(5): translational force per unit span (F_zeta, F_eta) [N/m].

    ``q = rho/2 (V_i^2 + V_T^2) = rho/2 V_T^2 / cos^2 phi``, alpha = theta - phi (Eq. 2); the
    eta component opposes the motion (sign -stroke). ``phi`` None: no induced velocity, phi = 0
    (the same values as an array of zeros, without its sine and cosine).
    """
    xp = namespace(theta, v_t, rho, *(() if phi is None else (phi,)), *co.lift_drag_params())
    if phi is None:
        alpha, s, c = theta, 0.0, 1.0
    else:
        alpha, s, c = theta - phi, xp.sin(phi), xp.cos(phi)
    cl, cd, _, _ = lift_drag(alpha, *co.lift_drag_params(), xp=xp, derivatives=False)
    qc = (0.5 * rho * chord) * (v_t / c) ** 2
    return qc * (cl * c - cd * s), -stroke * qc * (cl * s + cd * c)


def translational_moment(
    f_zeta, f_eta, sin_r, cos_r, stroke, r_dpsi, chord, x_f, rho, co: Coefficients
):
    """Eqs. (16)-(17): translational moment about the feather axis per unit span [N m / m].

    ``stroke C_M rho/2 (r dpsi)^2 c^2`` (C_M of Eq. 15 is positive nose-up, which is +M_xi on
    the upstroke and -M_xi on the downstroke) plus the translational force acting at
    ``x_cp_translational c`` from the leading edge (0.1946 c in the paper). The geometric angle
    theta has sin(theta) = sin(theta_r) and cos(theta) = stroke cos(theta_r).
    ``f_zeta`` None: no translational force (its coefficients exactly 0.0), the couple alone;
    None where the couple's coefficients are exactly 0.0 too.
    """
    parts = []
    if not (is_zero(co.cm_a) and is_zero(co.cm_b)):
        cm = pitching_coefficient(sin_r, stroke * cos_r, co)
        parts.append((stroke * cm) * (0.5 * rho) * (r_dpsi * chord) ** 2)
    if f_zeta is not None:
        arm = co.x_cp_translational * chord - x_f
        parts.append(normal_force_moment(f_zeta, f_eta, sin_r, cos_r, arm))
    return sum(parts[1:], parts[0]) if parts else None


def chord_point_motion(theta, v_t, dtheta_r, stroke, chord, x_f, x_point):
    """The motion through the air of the chord point ``x_point c`` from the leading edge
    (``x_point`` a fraction of the chord; 0.75 the three-quarter chord of thin-airfoil theory),
    which moves relative to the feather axis (``x_f`` from the leading edge) with the pitching:
    ``v_p = v + theta_r' e_xi x (s d) = v + s theta_r' n``, s = x_point c - x_f, d the chord
    (leading to trailing edge), n the section normal.

    In the section's direction of motion m (``stroke e_eta``) and ``e_zeta``, with q = stroke
    theta_r', the point's velocity is ``(v_t + s q sin(theta), -s q cos(theta))``; its parts
    normal to and along the chord are ``v_t sin(theta) + s q`` and ``v_t cos(theta)`` (pitching
    moves the chord points normal to the chord only: Pistolesi's theorem evaluates the
    circulatory force with this normal velocity at the three-quarter chord).

    Returns a dict of arrays: ``theta`` the point's angle of attack [rad] in [0, pi] (the angle
    from its motion to the leading-edge direction), ``side`` +1 where that angle lies on the
    same side as theta (toward e_zeta), -1 where the pitching turns it to the other side,
    ``speed`` [m/s] and ``v`` = (v_m, v_zeta), the velocity along m and e_zeta.
    """
    xp = namespace(theta, v_t, dtheta_r, chord)
    dv = (x_point * chord - x_f) * (stroke * dtheta_r)  # its velocity relative to the axis
    sin_t, cos_t = xp.sin(theta), xp.cos(theta)
    normal, along = v_t * sin_t + dv, v_t * cos_t
    sq = normal * normal + along * along
    at_rest = sq <= 0.0
    speed = xp.where(at_rest, 0.0, xp.sqrt(xp.where(at_rest, 1.0, sq)))  # finite gradient at rest
    return {
        "theta": xp.arctan2(xp.abs(normal), xp.where(at_rest, 1.0, along)),
        "side": xp.where(normal < 0, -1.0, 1.0),
        "speed": speed,
        "v": (v_t + dv * sin_t, -dv * cos_t),
    }


def translational_at_point(phi, point, sin_r, cos_r, stroke, chord, x_f, rho, co: Coefficients):
    """Eqs. (3)-(5) and (16)-(17) with the velocity of a chord point (:func:`chord_point_motion`)
    in place of the feather axis': the translational force per unit span (F_zeta, F_eta) [N/m]
    and its moment M_xi [N m / m].

    The lift and drag of :func:`translational_force` are taken at the point's angle of attack
    and speed, normal to and along its motion, and turned into the section's frame
    (``sin_r``, ``cos_r``, ``stroke`` as in :func:`translational_moment`); the pitching couple
    C_M of Eq. (15) is taken at the point's angle and speed too, and the force acts at
    ``x_cp_translational c`` as before. ``phi``: the induced angle at the point's angle of
    attack, or None. With the point on the feather axis this is :func:`translational_force`
    and :func:`translational_moment` exactly.
    """
    g_zeta, g_m = translational_force(phi, point["theta"], 1.0, 1.0, chord, rho, co)  # per V^2
    side, speed, (v_m, v_z) = point["side"], point["speed"], point["v"]
    # lift along side x (e_zeta turned by the point's motion), drag along its motion
    f_m = speed * (g_m * v_m - side * g_zeta * v_z)
    f_zeta = speed * (g_m * v_z + side * g_zeta * v_m)
    f_eta = stroke * f_m
    xp = namespace(point["theta"])
    couple = translational_moment(
        0.0, 0.0, xp.sin(point["theta"]), xp.cos(point["theta"]), 1.0, speed, chord, x_f, rho, co
    )
    arm = co.x_cp_translational * chord - x_f
    m_xi = (stroke * side) * couple + normal_force_moment(f_zeta, f_eta, sin_r, cos_r, arm)
    return f_zeta, f_eta, m_xi


def spanwise_drag(v_span, speed, chord, rho, co: Coefficients):
    """Drag of the flow along the span per unit span [N/m], along +span: ``-rho/2 C_sf c |V|
    V_span`` (``co.spanwise_drag`` = C_sf), with ``V_span`` the section's velocity relative to
    the air along the span and ``|V|`` its whole speed. The blade-element terms act normal to the
    span only; in forward flight the free stream has a spanwise part (a quarter of the speed for
    the WABBIT bumblebee), which meets skin friction and the drag of the wing's edges. A rigid
    wing rotating about its pivot has no spanwise velocity of its own, so in hover this is 0."""
    return (-0.5 * rho * co.spanwise_drag) * chord * speed * v_span


def spanwise_outflow(v_rot_sq, chord, rho, co: Coefficients):
    """Tipward force per unit span [N/m] of the root-to-tip flow a revolving wing drives:
    ``rho/2 C_so c (Omega r)^2`` along +span (``co.spanwise_outflow`` = C_so), with
    ``(Omega r)^2`` = ``v_rot_sq`` the squared speed of the section's feather-axis point from
    the wing's own rotation (the free stream left out: it drives no such flow). On a revolving
    wing the leading-edge vortex carries a spanwise flow from root to tip about as fast as the
    wing (Ellington et al. 1996, Nature 384; Lentink & Dickinson 2009, J. Exp. Biol. 212), whose
    shear pulls the wing toward its tip; the blade-element terms have no load along the span.
    An empirical form, linear in C_so: least squares on the WABBIT housefly and bumblebee give
    C_so = 0.10 and 0.12 (VALIDATION.md section 7), where the solver's wing-frame force has a
    spanwise part of 8% of the normal force's RMS that no other term carries."""
    return (0.5 * rho * co.spanwise_outflow) * chord * v_rot_sq


#: Blasius' laminar flat plate: the friction of one side is 0.664 rho U^2 c / sqrt(Re_c) per
#: unit span (Schlichting & Gersten, Boundary-Layer Theory, 9th ed., Eq. 6.59), both sides twice
BLASIUS_BOTH_SIDES = 1.328


def skin_friction(v_chord, v_span, chord, rho, nu, co: Coefficients):
    """Skin friction of both sides of a section per unit span, ``(T, F_span)`` [N/m]: the
    tension ``T`` along the chord from the leading to the trailing edge (:func:`along_chord`)
    and the force along +span.

    Blasius' laminar boundary layer of a flat plate in the flow along its surface, both sides:
    ``F = -C_f 1.328 rho sqrt(nu c |V_p|) V_p``, with ``V_p = (v_chord, v_span)`` the
    velocity of the section's feather-axis point relative to the air in the wing's plane
    (``v_chord`` along the chord, leading to trailing edge), ``nu`` [m^2/s] the kinematic
    viscosity and ``C_f`` = ``co.skin_friction`` (1 the laminar plate; separated flow, the
    wing's thickness and edges raise it). It scales as ``Re^-1/2`` relative to the dynamic
    pressure, which no constant coefficient of ``rho/2 c V^2`` does: it carries across
    Reynolds numbers (VALIDATION.md section 7). No moment about the feather axis (it acts in
    the chord's line)."""
    xp = namespace(v_chord, v_span, chord, nu, rho, co.skin_friction)
    sq = v_chord * v_chord + v_span * v_span
    moving = sq > 0
    speed = xp.sqrt(xp.where(moving, sq, 1.0))
    # sqrt(nu c |V_p|) with a finite gradient at rest
    k = xp.where(
        moving, (BLASIUS_BOTH_SIDES * rho * co.skin_friction) * xp.sqrt(nu * chord * speed), 0.0
    )
    return -k * v_chord, -k * v_span


def normal_force_moment(f_zeta, f_eta, sin_r, cos_r, arm):
    """Moment about the feather axis of a force acting ``arm`` [m] behind it: arm (F . n)."""
    return arm * (f_eta * sin_r - f_zeta * cos_r)


def added_mass_acceleration(r, chord, x_f, dpsi, ddpsi, sin_r, cos_r, ddtheta_r):
    """Eq. (7) written out for the paper's hover variables: a_n, the acceleration normal to the
    section at mid-chord [m/s^2],
    ``a_n = r psi'' sin(theta_r) + (c/2 - x_f)(psi'^2 cos(theta_r) sin(theta_r) + theta_r'')``
    (Eq. (7) exactly for x_f = 0). The forward model takes a_n from the full rigid motion
    (:func:`ubet.sections.section_kinematics`, equal to this in hover); this form serves the
    two-dimensional plate of :mod:`ubet.io.refcases`.
    """
    return (r * ddpsi) * sin_r + (0.5 * chord - x_f) * (dpsi**2 * (cos_r * sin_r) + ddtheta_r)


def added_mass_force(a_n, sin_r, cos_r, chord, rho, co: Coefficients, a_n_pitch=None, a_t=None):
    """Added-mass force per unit span (F_zeta, F_eta) [N/m] and its normal part ``F . n``
    [N/m], with the mass ``pi/4 rho c^2`` per unit span of Eq. (6).

    Without ``a_n_pitch`` this is the paper's Eqs. (6), (8), (9): ``a_n`` the mid-chord normal
    acceleration of Eq. (7) times ``added_mass_factor``. With ``a_n_pitch`` the normal
    acceleration is split as in Whitney & Wood (2010, J. Fluid Mech. 660, Eq. 2.40, without the
    velocity-times-rotation products that duplicate the rotational term): ``a_n`` is then the
    normal acceleration of the feather axis (factor ``added_mass_factor``) and ``a_n_pitch``
    that of the mid-chord relative to it from the wing's angular acceleration (factor
    ``added_mass_pitch_factor``, by default the same). ``a_t``: the chordwise acceleration of the
    feather axis, giving a tangential added-mass force ``-added_mass_tangential m' a_t`` along
    the chord (van Veen et al. 2022 keep such a term); it has no moment about the feather axis.
    """
    m = 0.25 * np.pi * rho * chord**2
    if a_n_pitch is None:
        if co.added_mass_pitch_factor is not None:
            raise CoefficientError(
                "added_mass_pitch_factor needs the split normal acceleration (pass a_n_pitch)"
            )
        f_n = (co.added_mass_factor * m) * a_n
    else:
        pitch = (
            co.added_mass_factor
            if co.added_mass_pitch_factor is None
            else co.added_mass_pitch_factor
        )
        f_n = m * (co.added_mass_factor * a_n + pitch * a_n_pitch)
    f_zeta, f_eta = f_n * cos_r, -f_n * sin_r
    if a_t is not None and not is_zero(co.added_mass_tangential):
        t_zeta, t_eta = along_chord(-(co.added_mass_tangential * m) * a_t, sin_r, cos_r)
        f_zeta, f_eta = f_zeta + t_zeta, f_eta + t_eta
    elif a_t is None and not is_zero(co.added_mass_tangential):
        raise CoefficientError("added_mass_tangential needs the chordwise acceleration a_t")
    return f_zeta, f_eta, -f_n


def along_chord(tension, sin_r, cos_r):
    """(F_zeta, F_eta) [N/m] of a force ``tension`` [N/m] along the chord from the leading to
    the trailing edge, ``d = -(cos_r e_eta + sin_r e_zeta)``. Its line of action is the chord,
    which crosses the feather axis: it has no moment M_xi."""
    return -tension * sin_r, -tension * cos_r


def added_mass_pitch_chordwise(dtheta_r, sin_r, cos_r, chord, x_f, rho, co: Coefficients):
    """Chordwise added-mass force of the pitching wing per unit span (F_zeta, F_eta) [N/m].

    Kirchhoff's equations of a body in fluid at rest (Lamb, Hydrodynamics, 6th ed., sect. 124)
    give the fluid's force in the body's frame as ``-dP/dt - omega x P``, P the added (impulse)
    momentum. For a plate section ``P = m' v_n n``, ``m' = pi/4 rho c^2`` (Eq. 6), v_n the
    mid-chord's velocity along the section normal n; ``-dP/dt`` is the normal added-mass force
    (:func:`added_mass_force`). The part of ``-omega x P`` of the pitching alone, with
    ``omega = theta_r'`` about the span and ``v_n = (c/2 - x_f) theta_r'``, lies along the
    chord, toward the trailing edge:

    ``T = C_ac pi/4 rho c^2 (c/2 - x_f) theta_r'^2``,  force ``T d`` (:func:`along_chord`),

    with ``C_ac`` = ``co.added_mass_pitch_chordwise`` (1 in potential flow, 0 the paper's
    model). Whitney & Wood (2010, J. Fluid Mech. 660, Eq. 2.40) discuss these velocity-times-
    rotation products of the added mass. ``dtheta_r`` [rad/s] is the section's rate of pitch
    about its span axis (either sign); the force has no moment about the feather axis.
    """
    tension = (
        (0.25 * np.pi * rho * co.added_mass_pitch_chordwise)
        * chord**2
        * (0.5 * chord - x_f)
        * dtheta_r**2
    )
    return along_chord(tension, sin_r, cos_r)


def rotational_drag(dtheta_r, sin_r, cos_r, chord, x_f, rho, co: Coefficients):
    """Rotational drag per unit span (Cai et al. 2021, J. Fluid Mech. 915, Eq. 2.13, written per
    blade element): each chord point a distance ``x`` behind the feather axis moves normal to
    the section at ``x theta_r'`` and meets a drag ``rho/2 C_rd (x theta_r')|x theta_r'|`` per
    unit chord, so

    ``F . n = -rho/2 C_rd theta_r'|theta_r'| int x|x| dx``,
    ``M_xi  = -rho/2 C_rd theta_r'|theta_r'| int x^2|x| dx``, x from -x_f to c - x_f.

    Returns (F_zeta, F_eta, M_xi) [N/m, N/m, N m/m]; ``C_rd`` is ``co.rotational_drag``.
    """
    xp = namespace(dtheta_r, chord)
    a, b = -x_f, chord - x_f
    i2 = (b * b * xp.abs(b) - a * a * xp.abs(a)) / 3.0
    i3 = (b**3 * xp.abs(b) - a**3 * xp.abs(a)) / 4.0
    q = (-0.5 * rho * co.rotational_drag) * dtheta_r * xp.abs(dtheta_r)
    f_n = q * i2
    return -f_n * cos_r, f_n * sin_r, q * i3


def rotational_force(
    v_t,
    dtheta_r,
    sin_r,
    cos_r,
    chord,
    x_f,
    rho,
    co: Coefficients,
    speed_ratio=None,
    mean_chord=None,
):
    """Eqs. (10), (13), (14): rotational force per unit span (F_zeta, F_eta) [N/m] and the normal
    force ``F . n`` [N/m]; ``F_rot = rho V_T c_rot theta_r' c^2`` with c_rot of Eq. (12).

    Optionally c_rot depends on the non-dimensional rotation rate of Eq. (11),
    ``c_rot = c_rot(Eq. 12) + c_rot_omega omega_hat`` with ``omega_hat = |theta_r'| c_bar / U_t``.
    ``V_T omega_hat = (V_T / U_t) |theta_r'| c_bar`` stays finite at reversal; ``speed_ratio`` is
    V_T / U_t (r / R in hover) and ``mean_chord`` c_bar, needed only when c_rot_omega != 0.
    """
    f_rot = (rho * rotational_coefficient(chord, x_f, co) * chord**2) * (v_t * dtheta_r)
    if not is_zero(co.c_rot_omega):
        if speed_ratio is None or mean_chord is None:
            raise CoefficientError(
                "c_rot_omega needs the rotation rate of Eq. (11): pass speed_ratio and mean_chord"
            )
        xp = namespace(dtheta_r)
        f_rot = f_rot + (rho * co.c_rot_omega * chord**2) * (
            speed_ratio * mean_chord * xp.abs(dtheta_r) * dtheta_r
        )
    return f_rot * cos_r, -f_rot * sin_r, -f_rot
