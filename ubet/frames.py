"""Frames and signs: the stroke direction, wing frame -> lift/drag/M_f, wing frame -> body frame,
and the normalisations of sections 2.3.3 and 3.2. The only module where stroke signs flip.
"""

from __future__ import annotations

import numpy as np

from .backend import namespace

__all__ = ["stroke_sign", "reversal_weight", "lift_drag_feather", "wing_to_body",
           "reference_velocity", "normalise"]


def _at_reversal(dpsi):
    """Samples where the flapping rate is zero to rounding."""
    scale = np.max(np.abs(dpsi)) if dpsi.size else 0.0
    return np.abs(dpsi) <= 1e-12 * scale


def stroke_sign(dpsi, ddpsi):
    """+1 on the upstroke (section moving along +eta, dpsi/dt > 0), -1 on the downstroke.

    At a reversal (dpsi/dt = 0 to rounding) the half stroke that is starting counts, i.e. the
    sign of psi''; this keeps a mirror-symmetric stroke exactly symmetric.
    """
    dpsi, ddpsi = np.asarray(dpsi, float), np.asarray(ddpsi, float)
    s = np.where(_at_reversal(dpsi), np.sign(ddpsi), np.sign(dpsi))
    return np.where(s == 0, 1.0, s)


def reversal_weight(dpsi, stroke):
    """The stroke sign for quantities defined per half stroke (D, M_f): +-1, and 0 at a sample
    exactly at a reversal, the mean of its two one-sided values. Counting such a sample wholly
    to one half stroke biases cycle means by O(1/n): +2.1% in the mean D of a symmetric stroke
    at 200 samples, +0.4% at 1000."""
    return np.where(_at_reversal(np.asarray(dpsi, float)), 0.0, stroke)


def lift_drag_feather(f_zeta, f_eta, m_xi, stroke):
    """Eqs. (18)-(20): lift L = F_zeta, drag D = -stroke F_eta, pitching moment about the
    feather axis M_f = stroke M_xi (positive nose-up on either half stroke)."""
    return f_zeta, -stroke * f_eta, stroke * m_xi


def wing_to_body(f_zeta, f_eta, rf_zeta, m_xi, psi, cg_y, cg_z):
    """Body-frame forces and the pitching moment about the centre of gravity (section 3.2).

    Body axes x left, y backward, z up; the feather axis is at angle psi from x in the stroke
    plane. ``rf_zeta`` is the span moment ``int r dF_zeta`` [N m]. Returns X, Y, Z [N] and
    ``M = M_x`` about the CG at (y, z) = (cg_y, cg_z) [N m], positive nose-down (a lift behind
    the CG gives M > 0), the sign of the paper's Table 3.
    """
    xp = namespace(f_zeta, f_eta, m_xi)
    s, c = xp.sin(psi), xp.cos(psi)
    x_force = -f_eta * s
    y_force = f_eta * c
    m_cg = s * rf_zeta - cg_y * f_zeta + cg_z * y_force + c * m_xi
    return x_force, y_force, f_zeta, m_cg


def reference_velocity(flapping_amplitude, r2, frequency):
    """U = 2 Psi_F r2 f [m/s], the mean velocity at r2 (section 2.3.3)."""
    return 2.0 * flapping_amplitude * r2 * frequency


def normalise(value, rho, U, area, chord=None):
    """Force -> 2 F / (rho U^2 S); moment (``chord`` = c_bar given) -> 2 M / (rho U^2 S c_bar)."""
    q = 0.5 * rho * U**2 * area
    return value / (q if chord is None else q * chord)
