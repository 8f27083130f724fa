"""Ocean current as a body-frame load on eq. (1).

Convention: ``direction_deg`` is the direction the current flows TOWARD, clockwise from north
(NED; 90 = toward east). The current velocity over ground is V_c = speed * [cos b, sin b] (north,
east) and in the body frame

    (u_c, v_c) = R(psi)^T V_c = speed * (cos(b - psi), sin(b - psi)).

Damping acts on the velocity relative to the water, nu_r = nu - nu_c. With the linear damping of
eq. (1), -D nu_r = -D nu + D nu_c, so the current is the load

    w = [d11 u_c, d22 v_c, 0]                                             (default)

This is exact for the damping of eq. (1) with a constant, irrotational current (Fossen 2021,
Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed., ch. 10.3 "ocean currents"
and the relative-velocity equations of motion, ch. 6/8). The Coriolis and added-mass terms of
eq. (1) keep the absolute (over-ground) velocity: a stated simplification. Its visible effect is a
spurious Munk moment (m11 - m22) u_c v_c on a hull drifting at an oblique heading (about 12 kN.m,
a few degrees of heading drift per minute, for the paper hull in 0.5 m/s at 45 deg).

``relative_coriolis=True`` removes the simplification: eq. (1) is then written entirely in the
relative velocity (valid because with m11, m22 lumping rigid-body and added mass, and the
rigid-body Coriolis parametrised independently of the linear velocity, M nu_r' + C(nu_r) nu_r +
D nu_r = tau holds for a constant irrotational current; Fossen 2021 ch. 10.3, the property on
irrotational constant ocean currents). Using nu_c' = [r v_c, -r u_c] this adds

    w += [(m11 - m22) r v_c,  (m11 - m22) r u_c,  (m11 - m22) (u_r v_r - u v)],

and a hull drifting with the current (nu = nu_c, r = 0) is then an exact equilibrium at any heading.
"""

from __future__ import annotations

import numpy as np


class Current:
    """Constant, uniform, irrotational current; loads(t_s, x) -> (N, 3) [N, N, N.m].

    d11, d22 (and m11, m22 for ``relative_coriolis``) are the hull coefficients of eq. (1):
    floats or arrays of shape (N,).
    """

    def __init__(self, speed_ms: float, direction_deg: float, d11, d22, m11=None, m22=None,
                 relative_coriolis: bool = False):
        self.speed_ms = float(speed_ms)
        self.direction_rad = float(np.deg2rad(direction_deg))
        self.d11, self.d22 = np.asarray(d11, float), np.asarray(d22, float)
        self.relative_coriolis = bool(relative_coriolis)
        if self.relative_coriolis:
            if m11 is None or m22 is None:
                raise ValueError("current.relative_coriolis: needs the hull's m11 and m22")
            self.dm = np.asarray(m11, float) - np.asarray(m22, float)

    def body_velocity_ms(self, psi_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(u_c, v_c) = R(psi)^T V_c, m/s, one pair per heading."""
        rel = self.direction_rad - psi_rad
        return self.speed_ms * np.cos(rel), self.speed_ms * np.sin(rel)

    def __call__(self, t_s: float, x: np.ndarray) -> np.ndarray:
        uc, vc = self.body_velocity_ms(x[:, 2])
        w = np.zeros((x.shape[0], 3))
        w[:, 0] = self.d11 * uc
        w[:, 1] = self.d22 * vc
        if self.relative_coriolis:
            u, v, r = x[:, 3], x[:, 4], x[:, 5]
            w[:, 0] += self.dm * r * vc
            w[:, 1] += self.dm * r * uc
            w[:, 2] = self.dm * ((u - uc) * (v - vc) - u * v)
        return w
