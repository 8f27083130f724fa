"""The cascade's kernels of controller.py, vectorized over L lanes (one lane = one follower of
one run): every function is its scalar twin (geometry.py, shunting.py, virtual_velocity.py,
sliding_mode.py, backstepping.py, limits.py) written over numpy arrays of shape (L,).

Bit-compatible by construction: every expression is the scalar one, term by term and in the same
order (IEEE +, -, *, / are exact per element, so the same parse gives the same bits), branches
are ``np.where`` on the same comparisons (``py_max``/``py_min`` keep Python's max/min tie and NaN
rules), and the transcendental functions are numpy's, which on x86-64 glibc give math's bits for
cos, sin, exp, atan2 (checked by tests/test_batch.py). ``wrap_pi`` is CPython's
``math.remainder`` algorithm over arrays. One exception: ``np.hypot`` is not CPython's
``math.hypot`` (it differs in the last bit for ~0.6 % of inputs); it only feeds the status
field dist_m, never the command.
"""

from __future__ import annotations

import numpy as np

TWO_PI = 2.0 * np.pi


def py_max(a, b):
    """Python's max(a, b): b if b > a else a (a NaN a stays, ties keep a)."""
    return np.where(b > a, b, a)


def py_min(a, b):
    """Python's min(a, b): b if b < a else a."""
    return np.where(b < a, b, a)


def wrap_pi(angle_rad):
    """geometry.wrap_pi over arrays: CPython's math.remainder(x, 2 pi) (m_remainder), then -pi -> pi."""
    x = np.asarray(angle_rad, dtype=float)
    absx = np.abs(x)
    m = np.fmod(absx, TWO_PI)
    c = TWO_PI - m
    tie = m - 2.0 * np.fmod(0.5 * (absx - m), TWO_PI)
    r = np.copysign(1.0, x) * np.where(m < c, m, np.where(m > c, -c, tie))
    return np.where(r == -np.pi, np.pi, r)


def clamp(x, limit):
    """limits.clamp: symmetric saturation |x| <= limit."""
    return np.where(x < -limit, -limit, np.where(x > limit, limit, x))


def switch(s, phi, boundary_layer: bool):
    """limits.switch: sgn(s) of (21), (29), or the boundary layer sat(s / phi)."""
    if boundary_layer:
        q = s / phi
        return np.where(q < -1.0, -1.0, np.where(q > 1.0, 1.0, q))
    return np.where(s > 0.0, 1.0, np.where(s < 0.0, -1.0, 0.0))


def integrate_conditionally(integral, increment, dtau_dint_sign, tau_unsat, tau_max):
    """limits.integrate_conditionally: frozen while saturated and pushing further in."""
    frozen = (np.abs(tau_unsat) > tau_max) & (np.copysign(1.0, tau_unsat) * dtau_dint_sign * increment > 0.0)
    return np.where(frozen, integral, integral + increment)


def formation_errors(own, leader, dist_m, angle_rad, dist_rate_ms, angle_rate_rads, offset_m):
    """geometry.formation_errors, eqs. (2)-(10). own: (x, y, psi) arrays; leader: (x, y, psi)
    scalars or arrays. Returns (e_x, e_y, e_psi, mu1, mu2, dist, angle)."""
    x_f, y_f, psi_f = own
    x_l, y_l, psi_l = leader
    xp = x_f + offset_m * np.cos(psi_f)  # (2)
    yp = y_f + offset_m * np.sin(psi_f)
    lx = x_l - xp  # (4)
    ly = y_l - yp
    a = angle_rad + psi_l
    ldx = -dist_m * np.cos(a)  # (6)
    ldy = -dist_m * np.sin(a)
    c, s = np.cos(psi_f), np.sin(psi_f)
    dx, dy = lx - ldx, ly - ldy
    e_x = c * dx + s * dy  # (8): R^T(psi_F) [l - l_d]
    e_y = -s * dx + c * dy
    e_psi = wrap_pi(psi_l - psi_f)
    b = angle_rad + e_psi
    mu1 = dist_rate_ms * np.cos(b) - dist_m * angle_rate_rads * np.sin(b)  # (10)
    mu2 = dist_rate_ms * np.sin(b) + dist_m * angle_rate_rads * np.cos(b)
    dist = np.hypot(lx, ly)  # status only (see the module docstring)
    angle = wrap_pi(np.arctan2(-ly, -lx) - psi_l)
    return e_x, e_y, e_psi, mu1, mu2, dist, angle


def shunting_step(v, e, a, b, d, dt_s, exact: bool):
    """shunting.shunting_step: eq. (14) over dt_s with e held; exact ZOH or Euler + clip."""
    f = np.where(e > 0.0, e, 0.0)  # (15)
    g = np.where(e < 0.0, -e, 0.0)
    if exact:
        rate = a + f + g
        v_inf = (b * f - d * g) / rate
        v_inf = np.where(np.isfinite(v_inf), v_inf, b * (f / rate) - d * (g / rate))
        return np.where(rate <= 0.0, v, v_inf + (v - v_inf) * np.exp(-rate * dt_s))
    nxt = v + dt_s * (-a * v + (b - v) * f - (d + v) * g)
    return py_min(py_max(nxt, -d), b)


def bioinspired_velocity(err, vx, vy, vpsi, leader_vel, r_f, dist_m, angle_rad, offset_m, k, k3, vl_sign,
                         ff_geometry: bool):
    """virtual_velocity.bioinspired_velocity, eq. (17); ff_geometry: FeedForward.GEOMETRY."""
    e_psi, mu1, mu2 = err[2], err[3], err[4]
    u_l, v_l, r_l = leader_vel
    ff_u = e_psi
    ff_v = e_psi if ff_geometry else vpsi
    cv, sv = np.cos(ff_v), np.sin(ff_v)
    g_u = (
        k * vx + u_l * cv - v_l * sv + vy * r_f
        - dist_m * r_l * np.sin(angle_rad + ff_u) + mu1
    )
    g_v = (
        k * vy - vx * r_f + u_l * sv + vl_sign * v_l * cv - offset_m * r_f
        + dist_m * r_l * np.cos(angle_rad + ff_v) + mu2
    )
    g_r = r_l + k3 * vpsi
    return g_u, g_v, g_r


def backstepping_velocity(err, leader_vel, r_f, dist_m, angle_rad, offset_m, k1, k2, k3, vl_sign):
    """virtual_velocity.backstepping_velocity, eq. (12)."""
    e_x, e_y, ep, mu1, mu2 = err[:5]
    u_l, v_l, r_l = leader_vel
    lever = angle_rad + ep
    ce, se = np.cos(ep), np.sin(ep)
    u_d = (
        k1 * e_x + u_l * ce - v_l * se + e_y * r_f
        - dist_m * r_l * np.sin(lever) + mu1
    )
    v_d = (
        k2 * e_y - e_x * r_f + u_l * se + vl_sign * v_l * ce
        - offset_m * r_f + dist_m * r_l * np.cos(lever) + mu2
    )
    r_d = r_l + k3 * ep
    return u_d, v_d, r_d


def surge_smc(hull, u, v, r, gamma_u, gamma_u_dot, int_e_u, lam1, eta1, phi1, bl: bool, d_u):
    """sliding_mode.surge_smc, eqs. (18)-(22). Returns (tau_u, s1)."""
    m11, m22, _, d11, _, _ = hull
    e_u = u - gamma_u
    s1 = e_u + lam1 * int_e_u  # (18)
    tau_eq = m11 * gamma_u_dot - lam1 * m11 * e_u - m22 * v * r + d11 * u - d_u  # (20)
    tau_sw = -eta1 * switch(s1, phi1, bl)  # (21)
    return tau_eq + tau_sw, s1  # (22)


def sway_yaw_smc(hull, u, v, r, u_dot, gamma_v, gamma_v_dot, int_e_v, g, d_v, d_v_dot, d_r):
    """sliding_mode.sway_yaw_smc, eqs. (23)-(30); g: (lam2, eta2, phi2, k_v, kv_sign, sw2_sign,
    u_floor, boundary_layer). Returns (tau_r, s2)."""
    m11, m22, m33, _, d22, d33 = hull
    lam2, eta2, phi2, k_v, kv_sign, sw2_sign, u_floor, bl = g
    v_dot = (-m11 * u * r - d22 * v + d_v) / m22  # sway row of (1)
    e_v = v - gamma_v
    e_v_dot = v_dot - gamma_v_dot  # (25)
    s2 = e_v_dot + 2.0 * lam2 * e_v + lam2 * lam2 * int_e_v  # (23)
    u_f = np.where(u > u_floor, u, u_floor)
    gain = m22 * m33 / (m11 * u_f)
    bracket = (
        (d22 / m22) * v_dot - d_v_dot / m22 + kv_sign * k_v * gamma_v_dot
        - 2.0 * lam2 * e_v_dot - lam2 * lam2 * e_v
    )
    tau_eq = -gain * bracket - m33 * u_dot * r / u_f - (m11 - m22) * u * v + d33 * r - d_r  # (28)
    tau_sw = sw2_sign * gain * eta2 * switch(s2, phi2, bl)  # (29)
    return tau_eq + tau_sw, s2  # (30)


def yaw_rate_smc(hull, u, v, r, r_ref, r_ref_dot, int_e_r, lam, eta, phi, bl: bool, d_r):
    """sliding_mode.yaw_rate_smc: the practical yaw-rate loop. Returns (tau_r, s_r)."""
    m11, m22, m33, _, _, d33 = hull
    e_r = r - r_ref
    s_r = e_r + lam * int_e_r
    tau = (
        m33 * (r_ref_dot - lam * e_r) - (m11 - m22) * u * v + d33 * r - d_r
        - eta * switch(s_r, phi, bl)
    )
    return tau, s_r


def backstepping_surge(hull, u, v, r, u_a, u_a_dot, k6):
    """backstepping.backstepping_surge, eq. (31)."""
    m11, m22, _, d11, _, _ = hull
    return m11 * (-k6 * (u - u_a) - (m22 / m11) * v * r + (d11 / m11) * u + u_a_dot)


def backstepping_yaw(hull, u, v, r, r_a, r_a_dot, k7):
    """backstepping.backstepping_yaw, eq. (32)."""
    m11, m22, m33, _, _, d33 = hull
    return m33 * (-k7 * (r - r_a) - ((m11 - m22) / m33) * u * v + (d33 / m33) * r + r_a_dot)
