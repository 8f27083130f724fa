"""Hull model, eq. (1), as a pure right-hand side vectorized over N vessels, and fixed-step RK4.

State x has shape (N, 6): [x_n_m, y_e_m, psi_rad, u_ms, v_ms, r_rads] (NED pose, body velocities).
Inputs: tau (N, 2) = [tau_u_n, tau_r_nm] held over the step (ZOH); loads w (N, 3) =
[d_u_n, d_v_n, d_r_nm] in the body frame.

    x' = u cos psi - v sin psi          m11 u' =  m22 v r - d11 u + tau_u + d_u
    y' = u sin psi + v cos psi          m22 v' = -m11 u r - d22 v + d_v
    psi' = r                            m33 r' = (m11 - m22) u v - d33 r + tau_r + d_r
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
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

    COEFFS = ("m11", "m22", "m33", "d11", "d22", "d33")  # the fields, in eq. (1)'s order

    @cached_property
    def floats(self) -> tuple[float, float, float, float, float, float] | None:
        """(m11, m22, m33, d11, d22, d33) as floats when every one is a scalar, else None."""
        vals = [getattr(self, k) for k in HullParams.COEFFS]
        return tuple(float(v) for v in vals) if all(np.ndim(v) == 0 for v in vals) else None

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in HullParams.COEFFS}

    @staticmethod
    def stack(hulls: list["HullParams"]) -> "HullParams":
        return HullParams(*(np.array([float(getattr(h, k)) for h in hulls]) for k in HullParams.COEFFS))


# Sec. 5 of the paper (m22, d22 as printed) and the Do-Jiang-Pan ship the paper cites, whose
# m22 = 177.9e3 kg, d22 = 147e3 kg/s (the paper's values look like copy slips).
HULL_PRESETS: dict[str, HullParams] = {
    "paper": HullParams(m11=120e3, m22=217.9e3, m33=636e5, d11=215e2, d22=117e3, d33=802e4),
    "do-jiang-pan": HullParams(m11=120e3, m22=177.9e3, m33=636e5, d11=215e2, d22=147e3, d33=802e4),
}


# fewer hulls than this (of one set of coefficients): eq. (1) in plain floats, a hull at a time.
# numpy's ~17 calls cost ~20 us a right-hand side whatever N; the floats 3 us for one hull, 6 for
# four, 20 for sixteen (measured). The same bits either way (tests/test_hull.py).
FLOAT_BELOW_HULLS = 16


def hull_rhs(x: np.ndarray, tau: np.ndarray, w: np.ndarray, p: HullParams) -> np.ndarray:
    """eq. (1): dx/dt for every vessel at once."""
    if x.shape[0] < FLOAT_BELOW_HULLS and p.floats is not None:
        try:
            return _hull_rhs_floats(x, tau, w, p.floats)
        except ValueError:  # math.cos(inf) raises where np.cos gives nan: a diverging run, the arrays say it
            pass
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


def _hull_rhs_floats(x: np.ndarray, tau: np.ndarray, w: np.ndarray, coeffs: tuple) -> np.ndarray:
    """hull_rhs one hull at a time, each expression as the array one evaluates it."""
    m11, m22, m33, d11, d22, d33 = coeffs
    cos, sin = math.cos, math.sin
    return np.array([(u * cos(psi) - v * sin(psi), u * sin(psi) + v * cos(psi), r,
                      (m22 * v * r - d11 * u + tu + du) / m11, (-m11 * u * r - d22 * v + dv) / m22,
                      ((m11 - m22) * u * v - d33 * r + tr + dr) / m33)
                     for (_, _, psi, u, v, r), (tu, tr), (du, dv, dr) in zip(x.tolist(), tau.tolist(), w.tolist())])


def rk4_step(f: Callable[[float, np.ndarray], np.ndarray], t: float, x: np.ndarray, h: float,
             k1: np.ndarray | None = None) -> np.ndarray:
    """Classic fixed-step RK4 for dx/dt = f(t, x); ``k1``: f(t, x), when the caller has it."""
    if k1 is None:
        k1 = f(t, x)
    k2 = f(t + 0.5 * h, x + 0.5 * h * k1)
    k3 = f(t + 0.5 * h, x + 0.5 * h * k2)
    k4 = f(t + h, x + h * k3)
    return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def hull_step(x: np.ndarray, tau: np.ndarray, loads: Callable[[float, np.ndarray], np.ndarray], p: HullParams,
              t: float, h: float, w0: np.ndarray | None = None) -> np.ndarray:
    """One RK4 step of eq. (1) under the held tau and the loads ``loads(t, x)``; ``w0``: loads(t, x)
    of this very state when the caller already evaluated them (the plant's record, the
    controller's tick), so the first stage does not call the loads again: the same call would
    give the same loads (environment/sampling.py: a call at a time already handed in only
    interpolates)."""
    return rk4_step(lambda tt, xs: hull_rhs(xs, tau, loads(tt, xs), p), t, x, h,
                    k1=None if w0 is None else hull_rhs(x, tau, w0, p))
