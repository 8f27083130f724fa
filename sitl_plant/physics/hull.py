"""Hull model, eq. (1), as a pure right-hand side vectorized over N vessels, and fixed-step RK4.

State x has shape (N, 6): [x_n_m, y_e_m, psi_rad, u_ms, v_ms, r_rads] (NED pose, body velocities).
Inputs: tau (N, 2) = [tau_u_n, tau_r_nm] held over the step (ZOH); loads w (N, 3) =
[d_u_n, d_v_n, d_r_nm] in the body frame.

    x' = u cos psi - v sin psi          m11 u' =  m22 v r - d11 u + tau_u + d_u
    y' = u sin psi + v cos psi          m22 v' = -m11 u r - d22 v + d_v
    psi' = r                            m33 r' = (m11 - m22) u v - d33 r + tau_r + d_r
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

STATE_FIELDS = ("x_m", "y_m", "psi_rad", "u_ms", "v_ms", "r_rads")


@dataclass(frozen=True)
class HullParams:
    """Coefficients of eq. (1); floats or arrays of shape (N,) for mixed fleets."""

    m11: float | np.ndarray
    m22: float | np.ndarray
    m33: float | np.ndarray
    d11: float | np.ndarray
    d22: float | np.ndarray
    d33: float | np.ndarray

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in ("m11", "m22", "m33", "d11", "d22", "d33")}

    @staticmethod
    def stack(hulls: list["HullParams"]) -> "HullParams":
        return HullParams(*(np.array([float(getattr(h, k)) for h in hulls]) for k in ("m11", "m22", "m33", "d11", "d22", "d33")))


# Sec. 5 of the paper (m22, d22 as printed) and the Do-Jiang-Pan ship the paper cites, whose
# m22 = 177.9e3 kg, d22 = 147e3 kg/s (the paper's values look like copy slips).
HULL_PRESETS: dict[str, HullParams] = {
    "paper": HullParams(m11=120e3, m22=217.9e3, m33=636e5, d11=215e2, d22=117e3, d33=802e4),
    "do-jiang-pan": HullParams(m11=120e3, m22=177.9e3, m33=636e5, d11=215e2, d22=147e3, d33=802e4),
}


def hull_rhs(x: np.ndarray, tau: np.ndarray, w: np.ndarray, p: HullParams) -> np.ndarray:
    """eq. (1): dx/dt for every vessel at once."""
    psi, u, v, r = x[:, 2], x[:, 3], x[:, 4], x[:, 5]
    c, s = np.cos(psi), np.sin(psi)
    out = np.empty_like(x)
    out[:, 0] = u * c - v * s
    out[:, 1] = u * s + v * c
    out[:, 2] = r
    out[:, 3] = (p.m22 * v * r - p.d11 * u + tau[:, 0] + w[:, 0]) / p.m11
    out[:, 4] = (-p.m11 * u * r - p.d22 * v + w[:, 1]) / p.m22
    out[:, 5] = ((p.m11 - p.m22) * u * v - p.d33 * r + tau[:, 1] + w[:, 2]) / p.m33
    return out


def rk4_step(f: Callable[[float, np.ndarray], np.ndarray], t: float, x: np.ndarray, h: float) -> np.ndarray:
    """Classic fixed-step RK4 for dx/dt = f(t, x)."""
    k1 = f(t, x)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = f(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
