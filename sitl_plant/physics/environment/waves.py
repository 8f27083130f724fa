"""Irregular, short-crested waves and their first-order (wave-frequency) loads.

Sea state. JONSWAP spectrum (DNV-RP-C205 sec. 3.5.5; Fossen 2021, Handbook of Marine Craft
Hydrodynamics and Motion Control, 2nd ed., ch. 10.2), w in rad/s, wp = 2 pi / Tp:

    S_PM(w) = 5/16 Hs^2 wp^4 w^-5 exp(-5/4 (w/wp)^-4)          (modified Pierson-Moskowitz)
    S_J(w)  = (1 - 0.287 ln gamma) S_PM(w) gamma^exp(-(w - wp)^2 / (2 sigma^2 wp^2)),
              sigma = 0.07 (w <= wp), 0.09 (w > wp);  gamma = 1 gives S_PM exactly.

Directional spreading D(theta) ~ cos^(2s)(theta - beta0) for |theta - beta0| < 90 deg (s = 1 is
the ITTC/Fossen 2/pi cos^2), beta0 = ``direction_deg``, the direction the waves travel TOWARD,
clockwise from north (NED; 0 = waves travelling north, i.e. coming from the south).

Discretisation: n_f frequency bins of width dw on [0.3 wp, 3 wp] times n_d direction bins of width
dtheta on beta0 +- 90 deg. Every (frequency, direction) component gets its own frequency, drawn
uniformly inside its bin (so the record does not repeat after 2 pi / dw and the elevation at a
point is ergodic), and a random phase; both come from ``np.random.default_rng(seed)``. Amplitudes
a_ij = sqrt(2 S(w_ij) D(theta_j) dw dtheta), then scaled by one factor so that sum a^2 / 2 =
Hs^2 / 16 exactly (compensates the tail cut off above 3 wp and the approximate JONSWAP
normalisation). Deep water: k = w^2 / g. Elevation (z up):

    eta(t, x_n, y_e) = sum a cos(w t - k (x_n cos theta + y_e sin theta) + phi).

Loads. Froude-Krylov force: the pressure of the undisturbed linear wave integrated exactly over a
rectangular box L x B x T centred at the origin of the body frame. Neglecting diffraction and
radiation is the long-wave approximation (wavelength >> B); there is no second-order (mean drift)
force (Faltinsen 1990, Sea Loads on Ships and Offshore Structures, Froude-Kriloff force and
long-wave approximation; Fossen 2021 ch. 10.2). With the dynamic pressure p = rho g a e^(kz) cos(theta_0 - k c x_b - k s y_b),
c = cos(beta_r), s = sin(beta_r), beta_r = theta - psi (wave direction relative to the bow:
0 = following, 180 deg = head seas, 90 deg = waves travelling to starboard), integrating
-grad p over the box gives, per component, with F0 = rho g a L B (1 - e^(-kT)),
S_L = sinc(k c L / 2), S_B = sinc(k s B / 2), sinc(z) = sin z / z, h(z) = 3 (sin z - z cos z) / z^3:

    X = -F0 S_L S_B cos(beta_r) sin(theta_0)
    Y = -F0 S_L S_B sin(beta_r) sin(theta_0)
    N =  F0 k sin(2 beta_r) / 24 [L^2 h(k c L/2) S_B - B^2 h(k s B/2) S_L] cos(theta_0)

theta_0 the phase at the vessel's position. For long waves X = -rho g L B T (d eta / d x_b): the
buoyancy of the displaced box on the wave slope; the yaw moment tends to
rho g a (1 - e^(-kT)) k L B (L^2 - B^2) / 24 sin(2 beta_r). Loads scale with Hs, with the hull's
L, B, T, and with heading through beta_r. The box has block coefficient 1, so the loads are an
upper estimate for a real hull form. They are zero-mean, at wave frequency, and large: for the
paper hull in Hs = 1.5 m, Tp = 7 s, rms surge ~50 kN in head seas and rms sway ~75 kN in beam seas
(the paper's disturbance is 4 kN).

Heading table. Per component the loads are a gain that depends on the hull's heading only, times
sin or cos of the phase at its position: X = sum gx sin(theta_0), Y = sum gy sin(theta_0),
N = sum gn cos(theta_0) (``fk_gains``). A fleet of one geometry (L, B, T floats) tabulates the gains
at HEADING_NODES headings over 2 pi, relative to the mean wave direction, and interpolates them
linearly in heading; each vessel's sums are taken against its two nodes' gains and then
interpolated, so a call costs the phases (two transcendentals per vessel and component) and four
sums, instead of six transcendentals and the gains' ~40 array operations. Its error is the
interpolation's, predicted from the table itself like sampling.py's: with D the second difference
of a gain over the nodes, relative rms sqrt(sum D^2 / 120 / sum g^2) over uniform headings and
random phases (``HeadingTable.rms_error``): 2-4e-5 for the sea-state sea and the paper hull, a
fiftieth of the 10 Hz sampling error, and measured at 0.96-1.07 times that (the sums over
components run in float32, einsum; their rounding is inside the measured error:
tests/test_environment.py). A
mixed fleet (per-vessel L, B, T) evaluates the gains at every call (``_fk_loads``, also the
reference the table is tested against). Cost (1000 vessels x 420 components, one core): ~6 ms a
call with the table, ~25-28 ms without; at the default load_rate_hz (sampling.py) one call per 10
physics steps.
"""

from __future__ import annotations

import numpy as np

G_MS2 = 9.81
RHO_WATER_KGM3 = 1025.0
OMEGA_RANGE_WP = (0.3, 3.0)


def jonswap_spectrum(omega_rads, hs_m: float, tp_s: float, gamma: float = 3.3) -> np.ndarray:
    """One-sided JONSWAP wave spectrum S(w), m^2 s/rad (formula in the module docstring)."""
    w = np.asarray(omega_rads, float)
    wp = 2.0 * np.pi / tp_s
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        s_pm = 5.0 / 16.0 * hs_m**2 * wp**4 * w**-5.0 * np.exp(-1.25 * (w / wp) ** -4.0)
    s_pm = np.where(w > 0.0, s_pm, 0.0)
    if gamma == 1.0:
        return s_pm
    sigma = np.where(w <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-((w - wp) ** 2) / (2.0 * sigma**2 * wp**2))
    return (1.0 - 0.287 * np.log(gamma)) * s_pm * peak


def _sinc_h(z):
    """(sin z / z, 3 (sin z - z cos z) / z^3), both 1 at z = 0.

    Below |z| = 0.2 their series to z^4 (truncation < 2e-8): in float32 (``_fk_loads``) the closed
    form of h cancels badly for small z (sin z - z cos z ~ z^3 / 3). Patched in only where needed:
    these are two of the six transcendentals per vessel x component of a wave-load evaluation.
    """
    sn, cs = np.sin(z), np.cos(z)
    with np.errstate(divide="ignore", invalid="ignore"):
        sinc = sn / z
        h = 3.0 * (sn - z * cs) / (z * z * z)
    small = np.abs(z) < 0.2
    if small.any():
        z2 = z[small] ** 2
        sinc[small] = 1.0 - z2 / 6.0 + z2 * z2 / 120.0
        h[small] = 1.0 - z2 / 10.0 + z2 * z2 / 280.0
    return sinc, h


def _col(v):
    """Scalar -> float array; per-vessel (N,) -> (N, 1) column for broadcasting over components."""
    a = np.asarray(v, float)
    return a[:, None] if a.ndim == 1 else a


def fk_force_scale(amp_m, k_radm, L, B, T, rho_kgm3: float = RHO_WATER_KGM3):
    """F0 = rho g a L B (1 - e^(-kT)) per component (module docstring); L, B, T as _col gives them."""
    return rho_kgm3 * G_MS2 * amp_m * L * B * (1.0 - np.exp(-k_radm * T))


def fk_gains(f0, k, c, s, length_m, beam_m):
    """(gx, gy, gn): the Froude-Krylov loads per component are X = gx sin(theta_0), Y = gy
    sin(theta_0), N = gn cos(theta_0) (formulas in the module docstring); c, s = cos, sin of
    beta_r, the wave direction relative to the bow. Broadcasts, in the inputs' float type."""
    (sl, hl), (sb, hb) = _sinc_h(0.5 * length_m * k * c), _sinc_h(0.5 * beam_m * k * s)
    f = f0 * sl * sb
    yaw = (f0 * k / 12.0) * (s * c) * (length_m * length_m * hl * sb - beam_m * beam_m * hb * sl)
    return -f * c, -f * s, yaw


def froude_krylov_box(t_s: float, x: np.ndarray, amp_m, omega_rads, k_radm, theta_rad, phase_rad,
                      length_m, beam_m, draft_m, rho_kgm3: float = RHO_WATER_KGM3) -> np.ndarray:
    """Body-frame Froude-Krylov loads (N, 3) [N, N, N.m] of a sum of regular waves on boxes.

    Components (M,) arrays; x (N, 6) states; length/beam/draft floats or (N,). Formulas in the
    module docstring. The gains evaluated at every call (no heading table).
    """
    L, B, T = _col(length_m), _col(beam_m), _col(draft_m)
    f0 = fk_force_scale(amp_m, k_radm, L, B, T, rho_kgm3)
    ct, st = np.cos(theta_rad), np.sin(theta_rad)
    return _fk_loads(t_s, x, f0, omega_rads, phase_rad, k_radm, ct, st, L, B)


# vessels per block of the kernels: their (block x components) float32 temporaries (~100 kB for
# 420 components) stay in cache instead of allocating and faulting in megabytes per operation
_BLOCK_ROWS = 64
TWO_PI = 2.0 * np.pi
# headings tabulated over 2 pi (relative to the mean wave direction) for a fleet of one geometry:
# 0.35 deg apart; 2-4e-5 rms of the loads for the sea-state sea (HeadingTable.rms_error), 10 MB float32
HEADING_NODES = 1024


def _phases(time_phase, xb, kx, ky):
    """theta_0 at each vessel of the block (rows) and component, reduced to [-pi, pi] in float64
    and then float32; the sin and cos of it."""
    th0 = time_phase - (xb[:, 0:1] * kx + xb[:, 1:2] * ky)
    th0 = (th0 - TWO_PI * np.rint(th0 / TWO_PI)).astype(np.float32)
    return np.sin(th0), np.cos(th0)


def _fk_loads(t_s, x, f0, omega, phase, k, ct, st, L, B):
    """froude_krylov_box with the state-independent parts precomputed (ct, st = cos, sin theta).

    Precision: the phase theta_0 is formed and reduced to [-pi, pi] in float64, then the
    (vessel x component) products and transcendentals run in float32 (numpy's float32 sin/cos
    are SIMD, its float64 ones are not: ~5x faster here) and the sums over components in float64.
    Error ~1e-7 of each component, ~1e-5 of the rms yaw load after the cancellation in the yaw
    bracket (measured), far below the sampling error (sampling.py). Each row is computed alone
    (per-block elementwise work, per-row sums), so a vessel's loads have the same bits whatever
    the number of vessels beside it (the batch engine relies on it, tests/test_batch.py).
    """
    n = x.shape[0]
    out = np.empty((n, 3))
    time_phase = np.remainder(omega * t_s + phase, TWO_PI)  # w t + phi, per component (float64)
    kx, ky = k * ct, k * st
    k32, ct32, st32, f0_32, l32, b32 = (np.asarray(a, np.float32) for a in (k, ct, st, f0, L, B))
    for i in range(0, n, _BLOCK_ROWS):
        rows = slice(i, i + _BLOCK_ROWS)
        xb = x[rows]
        sn, cs = _phases(time_phase, xb, kx, ky)
        psi = xb[:, 2:3]
        cp, sp = np.cos(psi).astype(np.float32), np.sin(psi).astype(np.float32)
        c, s = ct32 * cp + st32 * sp, st32 * cp - ct32 * sp  # cos, sin(theta - psi)
        f0b, lb, bb = (_rows(a, rows, n) for a in (f0_32, l32, b32))
        gx, gy, gn = fk_gains(f0b, k32, c, s, lb, bb)
        out[rows, 0] = np.sum((gx * sn).astype(np.float64), axis=1)
        out[rows, 1] = np.sum((gy * sn).astype(np.float64), axis=1)
        out[rows, 2] = np.sum((gn * cs).astype(np.float64), axis=1)
    return out


def _rows(a, rows: slice, n: int):
    """The block's rows of a per-vessel (N, 1) or (N, M) array; anything else broadcasts."""
    return a[rows] if a.ndim == 2 and a.shape[0] == n and n > 1 else a


class HeadingTable:
    """The gains of one geometry at HEADING_NODES headings phi_i = i 2 pi / nodes relative to the
    mean wave direction (module docstring, "Heading table").

    ``nodes`` (nodes, 6, M) float32: per node its gains (gx, gy, gn) and their steps to the next
    node, so that a vessel's loads are its node's sums plus frac x the steps' sums.
    ``rms_error`` (3,): the predicted relative rms error of (X, Y, N) over uniform headings.
    """

    def __init__(self, f0, k, rel_rad, length_m: float, beam_m: float, nodes: int = HEADING_NODES):
        self.n_nodes = nodes
        self.spacing_rad = TWO_PI / nodes
        phi = np.arange(nodes + 1)[:, None] * self.spacing_rad
        g = np.stack(fk_gains(f0, k, np.cos(rel_rad - phi), np.sin(rel_rad - phi), length_m, beam_m), axis=1)
        steps = g[1:] - g[:-1]  # (nodes, 3, M); node `nodes` is node 0 again
        self.nodes = np.concatenate([g[:-1], steps], axis=1).astype(np.float32)
        second = steps - np.roll(steps, 1, axis=0)  # second difference at every node (periodic)
        self.rms_error = np.sqrt(np.sum(second**2, axis=(0, 2)) / 120.0 / np.sum(g[:-1] ** 2, axis=(0, 2)))

    def loads(self, x, beta0_rad, time_phase, kx, ky) -> np.ndarray:
        """(N, 3) body-frame loads of the vessels x (N, 6), time_phase = w t + phi (M,)."""
        n = x.shape[0]
        pos = np.remainder(x[:, 2] - beta0_rad, TWO_PI) / self.spacing_rad  # node spacing is exact
        node = np.minimum(pos.astype(np.intp), self.n_nodes - 1)
        frac = pos - node
        sums = np.empty((n, 6))  # per vessel: X, Y, N at its node, then the sums of the steps
        for i in range(0, n, _BLOCK_ROWS):
            rows = slice(i, i + _BLOCK_ROWS)
            sn, cs = _phases(time_phase, x[rows], kx, ky)
            g = self.nodes[node[rows]]  # (block, 6, M)
            sums[rows, 0:2] = np.einsum("ncm,nm->nc", g[:, 0:2], sn)
            sums[rows, 3:5] = np.einsum("ncm,nm->nc", g[:, 3:5], sn)
            sums[rows, 2] = np.einsum("nm,nm->n", g[:, 2], cs)
            sums[rows, 5] = np.einsum("nm,nm->n", g[:, 5], cs)
        return sums[:, :3] + frac[:, None] * sums[:, 3:]


class IrregularWaves:
    """JONSWAP short-crested sea and its Froude-Krylov box loads; loads(t_s, x) -> (N, 3).

    hs_m significant wave height, tp_s peak period, gamma peak enhancement (1 = PM),
    direction_deg mean direction waves travel TOWARD (clockwise from north), spreading_s the s of
    cos^(2s), n_frequencies x n_directions components (n_directions = 1: long-crested, all
    energy at direction_deg), seed for the frequency jitter and the phases.
    length_m, beam_m, draft_m: box hull, floats (one geometry: the loads from a heading table,
    ``heading_table``) or (N,) arrays (a mixed fleet: the gains at every call).
    """

    def __init__(self, hs_m: float, tp_s: float, gamma: float = 3.3, direction_deg: float = 0.0,
                 spreading_s: float = 1.0, n_frequencies: int = 60, n_directions: int = 7, seed: int = 0,
                 length_m=32.0, beam_m=8.0, draft_m=1.0):
        self.hs_m, self.tp_s, self.gamma = float(hs_m), float(tp_s), float(gamma)
        self.length_m, self.beam_m, self.draft_m = length_m, beam_m, draft_m
        rng = np.random.default_rng(seed)
        wp = 2.0 * np.pi / self.tp_s
        lo, hi = OMEGA_RANGE_WP[0] * wp, OMEGA_RANGE_WP[1] * wp
        dw = (hi - lo) / n_frequencies
        w_bin = lo + dw * (np.arange(n_frequencies) + 0.5)
        self.beta0_rad = beta0 = np.deg2rad(direction_deg)
        if n_directions == 1:
            rel, d_weight = np.array([0.0]), np.array([1.0])
        else:
            dth = np.pi / n_directions
            rel = -0.5 * np.pi + dth * (np.arange(n_directions) + 0.5)
            d_weight = np.cos(rel) ** (2.0 * spreading_s)
            d_weight = d_weight / d_weight.sum()  # = D(theta_j) dtheta, sums to 1
        omega = (w_bin[:, None] + dw * (rng.random((n_frequencies, n_directions)) - 0.5)).ravel()
        rel = np.broadcast_to(rel, (n_frequencies, n_directions)).ravel()
        weight = np.broadcast_to(d_weight, (n_frequencies, n_directions)).ravel()
        amp = np.sqrt(2.0 * jonswap_spectrum(omega, self.hs_m, self.tp_s, self.gamma) * dw * weight)
        amp *= (self.hs_m / 4.0) / np.sqrt(0.5 * np.sum(amp**2))  # sum a^2/2 = m0 = Hs^2/16
        keep = amp > 0.0
        self.amp_m, self.omega_rads, self._rel_rad = amp[keep], omega[keep], rel[keep]
        self.theta_rad = beta0 + self._rel_rad
        self.k_radm = self.omega_rads**2 / G_MS2
        self.phase_rad = rng.uniform(0.0, 2.0 * np.pi, omega.size)[keep]
        L, B, T = _col(length_m), _col(beam_m), _col(draft_m)
        self._f0 = fk_force_scale(self.amp_m, self.k_radm, L, B, T)
        ct, st = np.cos(self.theta_rad), np.sin(self.theta_rad)
        self._kx, self._ky = self.k_radm * ct, self.k_radm * st
        self._fk = (self._f0, self.omega_rads, self.phase_rad, self.k_radm, ct, st, L, B)
        self._one_geometry = L.ndim == 0 and B.ndim == 0 and T.ndim == 0
        self._table: HeadingTable | None = None

    @property
    def heading_table(self) -> HeadingTable | None:
        """The gains tabulated over heading (built at the first use), None for a mixed fleet."""
        if self._table is None and self._one_geometry:
            self._table = HeadingTable(self._f0, self.k_radm, self._rel_rad, float(self.length_m), float(self.beam_m))
        return self._table

    def elevation_m(self, t_s, x_n_m, y_e_m) -> np.ndarray:
        """Surface elevation eta (m, up) at times/points broadcast together (any shapes)."""
        t, xn, ye = np.broadcast_arrays(*(np.asarray(a, float) for a in (t_s, x_n_m, y_e_m)))
        shape = t.shape
        t, xn, ye = t.reshape(-1, 1), xn.reshape(-1, 1), ye.reshape(-1, 1)
        out = np.empty(t.shape[0])
        step = max(1, 2_000_000 // self.amp_m.size)  # bound the (points x components) temporary
        for i in range(0, t.shape[0], step):
            sl = slice(i, i + step)
            ph = (self.omega_rads * t[sl] - self.k_radm * (xn[sl] * np.cos(self.theta_rad)
                  + ye[sl] * np.sin(self.theta_rad)) + self.phase_rad)
            out[sl] = np.cos(ph) @ self.amp_m
        return out.reshape(shape)

    def __call__(self, t_s: float, x: np.ndarray) -> np.ndarray:
        table = self.heading_table
        if table is None:
            return _fk_loads(t_s, x, *self._fk)
        time_phase = np.remainder(self.omega_rads * t_s + self.phase_rad, TWO_PI)
        return table.loads(x, self.beta0_rad, time_phase, self._kx, self._ky)
