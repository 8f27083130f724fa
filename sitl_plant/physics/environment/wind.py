"""Wind: mean speed + optional gusts, loads from the relative wind (Fossen 2021 ch. 10.1).

Convention: ``direction_deg`` is the direction the wind comes FROM, clockwise from north
(meteorological; 0 = northerly wind, blowing toward the south). Speed V(t) = speed_ms + v_g(t) along
that fixed direction, the same for every vessel (no spatial coherence modelled).

Gusts: harmonic sum with the Harris (1971) spectrum shape (Fossen 2021 ch. 10.1), x = 1800 f / V,

    S(f) ~ 1 / (2 + x^2)^(5/6),    f in [1/600, 0.5] Hz (fluctuations about a 10-min mean),

discretised into ``N_GUST`` log-spaced bins, each component at a random frequency inside its bin and
a random phase (``np.random.default_rng(seed)``), amplitudes a_i = sqrt(2 S(f_i) df_i) scaled so that
sum a_i^2 / 2 = gust_std_ms^2 exactly. Stateless: v_g(t) = sum a_i cos(2 pi f_i t + phi_i), so the
load is a pure function of t (safe for RK4 sub-steps and repeated calls); mean 0 over long times.
For reference, the full Harris spectrum with surface drag coefficient kappa = 0.0026 has
std 2.58 sqrt(kappa) V = 0.13 V.

Relative wind: wind velocity in the body frame u_w = -V cos(chi - psi), v_w = -V sin(chi - psi)
(chi = from-direction); hull velocity over ground (u, v) from x; u_rw = u - u_w, v_rw = v - v_w,
V_rw = |(u_rw, v_rw)|, gamma_rw = atan2(v_rw, u_rw) the angle the apparent wind comes from
(0 = on the bow, +90 deg = from starboard). Loads (Fossen 2021 ch. 10.1, simple cosine/sine
coefficients C_X = -c_x cos, C_Y = -c_y sin, C_N = -c_n sin 2 gamma_rw in our sign convention):

    F(nu) = 0.5 rho_a V_rw^2 [-c_x A_F cos gamma_rw, -c_y A_L sin gamma_rw, -c_n A_L L sin 2 gamma_rw]
          = -0.5 rho_a [c_x A_F u_rw V_rw, c_y A_L v_rw V_rw, 2 c_n A_L L u_rw v_rw].

Fossen's ranges: c_x 0.50..0.90, c_y 0.70..0.95, c_n 0.05..0.20 (defaults 0.7, 0.8, 0.1).
The still-air drag of a hull moving in calm air is taken to be part of the identified damping D of
eq. (1), so the load applied is the increment due to the wind, w = F(u_rw, v_rw) - F(u, v): exactly
zero for zero wind, and equal to F of the wind alone for a hull at rest (then a function of V^2).
"""

from __future__ import annotations

import numpy as np

RHO_AIR_KGM3 = 1.225
HARRIS_LENGTH_M = 1800.0
GUST_BAND_HZ = (1.0 / 600.0, 0.5)
N_GUST = 100


class Wind:
    """Mean wind + Harris gusts; loads(t_s, x) -> (N, 3) [N, N, N.m].

    frontal_area_m2 A_F, lateral_area_m2 A_L, length_m L: floats or (N,) arrays.
    """

    def __init__(self, speed_ms: float, direction_deg: float = 0.0, gust_std_ms: float = 0.0, seed: int = 0,
                 cx: float = 0.7, cy: float = 0.8, cn: float = 0.1,
                 frontal_area_m2=60.0, lateral_area_m2=180.0, length_m=32.0):
        self.speed_ms, self.gust_std_ms = float(speed_ms), float(gust_std_ms)
        self.direction_rad = float(np.deg2rad(direction_deg))
        a_f, a_l, length = (np.asarray(v, float) for v in (frontal_area_m2, lateral_area_m2, length_m))
        self._kx = 0.5 * RHO_AIR_KGM3 * cx * a_f
        self._ky = 0.5 * RHO_AIR_KGM3 * cy * a_l
        self._kn = RHO_AIR_KGM3 * cn * a_l * length  # 0.5 * 2
        self.gust_amp_ms = np.zeros(0)
        self.gust_freq_hz = np.zeros(0)
        self.gust_phase_rad = np.zeros(0)
        if self.gust_std_ms > 0.0:
            if self.speed_ms <= 0.0:
                raise ValueError("wind.gust_std_ms: must be 0 when wind.speed_ms is 0 (Harris needs a mean speed)")
            rng = np.random.default_rng(seed)
            edges = np.geomspace(*GUST_BAND_HZ, N_GUST + 1)
            df = np.diff(edges)
            f = edges[:-1] + df * rng.random(N_GUST)
            xh = HARRIS_LENGTH_M * f / self.speed_ms
            amp = np.sqrt(2.0 * df / (2.0 + xh**2) ** (5.0 / 6.0))
            self.gust_amp_ms = amp * self.gust_std_ms / np.sqrt(0.5 * np.sum(amp**2))
            self.gust_freq_hz = f
            self.gust_phase_rad = rng.uniform(0.0, 2.0 * np.pi, N_GUST)

    def gust_ms(self, t_s) -> np.ndarray:
        """Gust speed v_g(t), m/s (t scalar or array)."""
        t = np.asarray(t_s, float)
        ph = 2.0 * np.pi * self.gust_freq_hz * t[..., None] + self.gust_phase_rad
        return np.cos(ph) @ self.gust_amp_ms

    def speed_at_ms(self, t_s) -> np.ndarray:
        """Wind speed V(t) = mean + gust, m/s (may dip below 0 = reversal for very large gusts)."""
        return self.speed_ms + self.gust_ms(t_s)

    def _aero(self, u, v) -> np.ndarray:
        vr = np.hypot(u, v)
        return -np.stack([self._kx * u * vr, self._ky * v * vr, self._kn * u * v], axis=1)

    def __call__(self, t_s: float, x: np.ndarray) -> np.ndarray:
        speed = self.speed_ms + (float(self.gust_ms(t_s)) if self.gust_amp_ms.size else 0.0)
        if speed == 0.0:
            return np.zeros((x.shape[0], 3))
        rel = self.direction_rad - x[:, 2]
        u, v = x[:, 3], x[:, 4]
        u_rw = u + speed * np.cos(rel)
        v_rw = v + speed * np.sin(rel)
        return self._aero(u_rw, v_rw) - self._aero(u, v)
