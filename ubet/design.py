"""Gradients for design: cycle-mean loads and aerodynamic power of a hover case as
differentiable functions of its kinematic parameters, by torch autograd through the forward
model itself (:func:`ubet.simulate.wing_loads`, the one motion path, on torch tensors; the
induced-velocity root has implicit-function gradients, :func:`ubet.backend.solve_root`).

The parameters are those of :mod:`ubet.sweep` and mean the same (tested against
:func:`ubet.sweep.apply` + :func:`ubet.simulate`): ``stroke_amplitude_deg`` the peak-to-peak
flapping angle, ``rotation_amplitude_deg`` the peak-to-peak rotation angle at the outermost
station (every station's oscillating part scaled alike), ``frequency`` [Hz]. Scaling an
angle's oscillating part by k about its cycle mean scales its rates by k, and the frequency
scales d/dt by f; so the base kinematics are evaluated once per phase t/T and every
kinematic state of the design space is an affine map of it, through which gradients flow.

Power: :mod:`ubet.rigid`'s ``P_aero`` (:func:`ubet.frames.span_loads`), minus the load times
the section velocity and the pitching couple times the pitch rate, integrated over the span:
the power the wing gives the air [W], positive when flapping.

Example::

    import torch
    from ubet.design import HoverDesign
    d = HoverDesign(load_case("ubet/data/paper_kubeetle/chi_0.toml"))
    a = torch.tensor(100.0, dtype=torch.float64, requires_grad=True)
    out = d.cycle_means(stroke_amplitude_deg=a)
    (out["L"] / out["P"]).backward()       # a.grad: d(lift per power)/d(amplitude) [N/W/deg]
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .errors import UBETError

__all__ = ["HoverDesign", "DESIGN_PARAMETERS", "CHANNELS"]

DESIGN_PARAMETERS = ("stroke_amplitude_deg", "rotation_amplitude_deg", "frequency")
#: cycle means returned: lift, drag, feather moment (Eqs. 18-20), body Z, power [W]
CHANNELS = ("L", "D", "M_f", "Z", "P")


def _torch():
    try:
        import torch
    except ImportError as err:  # pragma: no cover - depends on the install
        raise UBETError(f"ubet.design needs torch (pip install torch==2.13.0): {err}") from None
    return torch


class HoverDesign:
    """A hover case (:class:`~ubet.simulate.Case`) as a differentiable function of its
    kinematic parameters at ``n_time`` x ``n_span``.

    :meth:`cycle_means` takes floats or torch tensors (requires_grad for gradients) and returns
    torch scalars; parameters not given keep the base case's values.
    """

    def __init__(self, case, n_time: int = 200, n_span: int = 20):
        from .frames import reversal_weight, stroke_sign
        from .simulate import Discretisation
        from .sweep import _cycle_mean_and_ptp

        if hasattr(case, "motion"):
            raise UBETError(
                "ubet.design takes a hover case ([kinematics]); rigid-wing cases run on NumPy only"
            )
        Discretisation(n_time, n_span)
        torch = _torch()
        self.case, self.n_time, self.n_span = case, n_time, n_span
        kin, wing = case.kinematics, case.wing
        self.el = wing.elements(n_span)
        tau = np.arange(n_time) / n_time
        st = kin.evaluate(tau, 1.0, self.el.r / wing.span)  # d/dtau: rates per unit phase
        psi_mean, psi_ptp = _cycle_mean_and_ptp(kin.psi)
        tip_mean, tip_ptp = _cycle_mean_and_ptp(kin.rotation[-1])
        if psi_ptp <= 0 or tip_ptp <= 0:
            raise UBETError("the base case's flapping or rotation angle does not vary")
        self.base = {
            "stroke_amplitude_deg": float(np.degrees(psi_ptp)),
            "rotation_amplitude_deg": float(np.degrees(tip_ptp)),
            "frequency": case.conditions.frequency,
        }
        means = np.array([_cycle_mean_and_ptp(s)[0] for s in kin.rotation])
        w_root, W = kin.span_weights(self.el.r / wing.span)
        root = 0.0 if kin.root_rotation is None else kin.root_rotation
        theta_fixed = w_root * root + W @ means  # (n_span,)
        t = lambda a: torch.as_tensor(np.ascontiguousarray(a, float), dtype=torch.float64)  # noqa: E731
        self._psi = (psi_mean, t(st.psi - psi_mean), t(st.dpsi), t(st.ddpsi))
        self._theta = (
            t(theta_fixed[:, None] + 0.0 * st.theta_r),
            t(st.theta_r - theta_fixed[:, None]),
            t(st.dtheta_r),
            t(st.ddtheta_r),
        )
        self._psi_ptp, self._tip_ptp = psi_ptp, tip_ptp
        self._weight = t(reversal_weight(st.dpsi, stroke_sign(st.dpsi, st.ddpsi)))
        self._r, self._chord, self._xf = t(self.el.r), t(self.el.chord), t(self.el.x_f)
        self._tau = tau

    def state(self, stroke_amplitude_deg=None, rotation_amplitude_deg=None, frequency=None):
        """The kinematic state (torch tensors) and flapping amplitude Psi_F [rad] at these
        parameters."""
        from .kinematics import KinematicState

        torch = _torch()
        p = self._params(stroke_amplitude_deg, rotation_amplitude_deg, frequency)
        ks = torch.deg2rad(p["stroke_amplitude_deg"]) / self._psi_ptp
        kr = torch.deg2rad(p["rotation_amplitude_deg"]) / self._tip_ptp
        f = p["frequency"]
        m, psi, dpsi, ddpsi = self._psi
        fixed, theta, dtheta, ddtheta = self._theta
        state = KinematicState(
            t=torch.as_tensor(self._tau, dtype=torch.float64) / f,
            psi=m + ks * psi,
            dpsi=ks * f * dpsi,
            ddpsi=ks * f**2 * ddpsi,
            theta_r=fixed + kr * theta,
            dtheta_r=kr * f * dtheta,
            ddtheta_r=kr * f**2 * ddtheta,
            theta_r_stations=None,
        )
        return state, ks * self._psi_ptp, f

    def _params(self, stroke, rotation, frequency):
        torch = _torch()
        given = {
            "stroke_amplitude_deg": stroke,
            "rotation_amplitude_deg": rotation,
            "frequency": frequency,
        }
        out = {}
        for k, v in given.items():
            v = self.base[k] if v is None else v
            out[k] = (
                v if isinstance(v, torch.Tensor) else torch.tensor(float(v), dtype=torch.float64)
            )
        return out

    def cycle_means(
        self,
        stroke_amplitude_deg=None,
        rotation_amplitude_deg=None,
        frequency=None,
        coefficients=None,
    ) -> dict:
        """``{channel: torch scalar}`` for :data:`CHANNELS` (total of all components): L, D,
        M_f as :func:`ubet.simulate` gives them, Z = L, and the mean aerodynamic power P [W].
        ``coefficients`` default: the case's."""
        from .frames import lift_drag_feather
        from .geometry import SpanElements
        from .simulate import COMPONENTS, wing_loads

        state, psi_f, f = self.state(stroke_amplitude_deg, rotation_amplitude_deg, frequency)
        el = SpanElements(r=self._r, dr=self.el.dr, chord=self._chord, x_f=self._xf)
        co = coefficients or self.case.coefficients
        loads = wing_loads(
            state, el, psi_f, self.case.conditions.density, co, self.case.induced_velocity
        )
        F_zeta, F_eta, M_xi, P = (
            sum(loads[c][k] for c in COMPONENTS) for k in ("F_zeta", "F_eta", "M_xi", "P")
        )
        L, D, M_f = lift_drag_feather(F_zeta, F_eta, M_xi, self._weight)
        return {"L": L.mean(), "D": D.mean(), "M_f": M_f.mean(), "Z": L.mean(), "P": P.mean()}

    def case_at(self, **values):
        """The :class:`~ubet.simulate.Case` these parameters stand for (through
        :func:`ubet.sweep.apply`), for checks and for the NumPy path."""
        from .sweep import apply

        return apply(self.case, {k: float(v) for k, v in values.items()}, self.n_time, self.n_span)

    def replace(self, **changes):
        """A design of ``dataclasses.replace(case, **changes)`` (e.g. other coefficients)."""
        return HoverDesign(dataclasses.replace(self.case, **changes), self.n_time, self.n_span)
