"""Collocation matrices: Chebyshev-Gauss-Radau in the polar direction, Fourier in azimuth.

Polar direction: ``n`` Chebyshev-Gauss-Radau points ``x_j = cos(2 pi j / (2n - 1))`` of
``[-1, 1]`` containing ``x = 1`` but not ``x = -1``, mapped to ``Theta = theta_w (1 + x) / 2``
on ``(0, theta_w]``: the wall is node 0, the pole is not a node.  Interpolation and
differentiation use the barycentric formula, which also extrapolates to the pole.

Azimuth: ``m`` equispaced points of one period ``[-L/2, L/2)``, ``m`` odd so that the
grid is mirror symmetric (``phi -> -phi``, ``phi = 0`` is a node) and there is no
Nyquist mode (with even ``m`` that mode has zero collocation derivative and leaves the
velocity scale of its own ``theta``-equation undetermined: a singular Jacobian).  A
mirror-symmetric field is stored on the nodes ``phi >= 0`` (even) or ``phi > 0`` (odd)
only; :func:`parity_extension` rebuilds the period (cosine resp. sine collocation).
"""

import numpy as np

__all__ = [
    "radau_nodes",
    "barycentric_weights",
    "barycentric_matrix",
    "differentiation_matrix",
    "chebyshev_vandermonde",
    "fourier_nodes",
    "fourier_differentiation",
    "trigonometric_matrix",
    "parity_extension",
    "AzimuthMap",
    "SegmentMap",
    "WallMap",
]


def radau_nodes(n):
    """Chebyshev-Gauss-Radau points of ``[-1, 1]``, descending from ``x_0 = 1``."""
    if n < 1:
        raise ValueError("need at least one node")
    return np.cos(2.0 * np.pi * np.arange(n) / (2 * n - 1))


def barycentric_weights(x):
    """Barycentric weights ``1 / prod_{k != j} (x_j - x_k)``, rescaled to max 1."""
    x = np.asarray(x, dtype=float)
    diff = x[:, None] - x[None, :]
    np.fill_diagonal(diff, 1.0)
    # Work with logarithms: the raw products under/overflow for a few hundred nodes.
    sign = np.prod(np.sign(diff), axis=1)
    logw = -np.sum(np.log(np.abs(diff)), axis=1)
    return sign * np.exp(logw - logw.max())


def barycentric_matrix(x, w, t):
    """Matrix ``B`` with ``p(t) = B @ p(x)`` for the interpolant through nodes ``x``.

    Targets that coincide with a node get the corresponding unit row.
    """
    t = np.asarray(t, dtype=float).ravel()
    d = t[:, None] - x[None, :]
    exact = d == 0.0
    d[exact] = 1.0
    k = w[None, :] / d
    B = k / k.sum(axis=1, keepdims=True)
    hit = exact.any(axis=1)
    B[hit] = exact[hit].astype(float)
    return B


def differentiation_matrix(x, w):
    """First-derivative matrix of the polynomial interpolant (negative-sum trick)."""
    d = x[:, None] - x[None, :]
    np.fill_diagonal(d, 1.0)
    D = (w[None, :] / w[:, None]) / d
    np.fill_diagonal(D, 0.0)
    np.fill_diagonal(D, -D.sum(axis=1))
    return D


def chebyshev_vandermonde(x, n):
    """``V[i, k] = T_k(x_i)`` for ``k < n``: Chebyshev coefficients to values at ``x``."""
    return np.cos(np.outer(np.arccos(np.clip(np.asarray(x, dtype=float), -1.0, 1.0)), np.arange(n)))


def fourier_nodes(m, period):
    """``m`` (odd) points ``-period/2 + (j + 1/2) period/m``: mirror symmetric, ``phi = 0`` included."""
    return -0.5 * period + (np.arange(m) + 0.5) * period / m


def _check_odd(m):
    if m < 1 or m % 2 == 0:
        raise ValueError("the Fourier grid needs an odd number of points (no Nyquist mode)")


def fourier_differentiation(m, period):
    """Spectral first derivative on :func:`fourier_nodes` (``m`` odd: exact on every mode)."""
    _check_odd(m)
    if m == 1:
        return np.zeros((1, 1))
    h = 2.0 * np.pi / m
    k = np.arange(m)
    diff = k[:, None] - k[None, :]
    with np.errstate(divide="ignore"):
        D = 0.5 * (-1.0) ** diff / np.sin(0.5 * h * diff)
    np.fill_diagonal(D, 0.0)
    return D * (2.0 * np.pi / period)


def trigonometric_matrix(m, period, t):
    """Matrix ``F`` with ``u(t) = F @ u(nodes)`` for the trigonometric interpolant (``m`` odd)."""
    _check_odd(m)
    t = np.asarray(t, dtype=float).ravel()
    if m == 1:
        return np.ones((t.size, 1))
    nodes = fourier_nodes(m, period)
    x = 2.0 * np.pi * (t[:, None] - nodes[None, :]) / period
    # Periodic cardinal function for odd m: sin(m x / 2) / (m sin(x / 2)).
    s = np.sin(0.5 * x)
    near = np.abs(s) < 1e-14
    F = np.sin(0.5 * m * x) / (m * np.where(near, 1.0, s))
    # At a node (x = 2 pi k) the limit is cos(m pi k) / cos(pi k) = 1 for odd m.
    F[near] = 1.0
    return F


def parity_extension(m, parity):
    """Matrix from the values at ``phi >= 0`` (even) or ``phi > 0`` (odd) to the whole grid.

    The ``m`` (odd) nodes are mirror pairs ``j <-> m - 1 - j`` about the centre node
    ``phi = 0``, where an odd field vanishes.  Returns an ``m x (m+1)/2`` matrix for
    ``parity = +1`` (cosine collocation) and ``m x (m-1)/2`` for ``-1`` (sine).
    """
    _check_odd(m)
    c = (m - 1) // 2
    if parity == 1:
        E = np.zeros((m, c + 1))
        E[c:, :] = np.eye(c + 1)
        E[:c, 1:] = np.eye(c)[::-1]
    else:
        E = np.zeros((m, c))
        E[c + 1:, :] = np.eye(c)
        E[:c, :] = -np.eye(c)[::-1]
    return E


class AzimuthMap:
    """Periodic stretching ``phi(tau)`` that clusters Fourier nodes at ``q`` corners.

    ``q phi = g(q tau)`` with ``g(t) = 2 atan(kappa tan(t / 2))``: ``g`` is odd, fixes
    the multiples of ``pi`` and has slope ``1 / kappa`` at ``t = pi``, so the nodes are
    ``kappa`` times denser at ``phi = pi/q (mod 2 pi/q)`` (the corners of a p-norm
    square for ``q = 4``) and sparser mid-wall.  It commutes with the mirror
    ``phi -> -phi`` and with rotations by ``2 pi / q``, so every reduction keeps its
    meaning.  Collocation stays Fourier in ``tau``; ``kappa = 1`` is the identity.  The
    map's own singularities lie at ``Im t = 2 atanh(1/kappa)``, which bounds the useful
    ``kappa`` (a few).
    """

    def __init__(self, q=1, kappa=1.0):
        self.q = int(q)
        self.kappa = float(kappa)
        if self.q < 1 or not (self.kappa >= 1.0):
            raise ValueError("AzimuthMap needs q >= 1 and kappa >= 1")

    @property
    def identity(self):
        return self.kappa == 1.0

    @staticmethod
    def _wrap(t):
        n = np.floor((t + np.pi) / (2.0 * np.pi))
        return t - 2.0 * np.pi * n, 2.0 * np.pi * n

    def phi(self, tau):
        t0, shift = self._wrap(self.q * np.asarray(tau, dtype=float))
        g = 2.0 * np.arctan2(self.kappa * np.sin(0.5 * t0), np.cos(0.5 * t0))
        return (g + shift) / self.q

    def dphi(self, tau):
        t = self.q * np.asarray(tau, dtype=float)
        return self.kappa / (np.cos(0.5 * t) ** 2 + self.kappa**2 * np.sin(0.5 * t) ** 2)

    def tau(self, phi):
        s0, shift = self._wrap(self.q * np.asarray(phi, dtype=float))
        t = 2.0 * np.arctan2(np.sin(0.5 * s0) / self.kappa, np.cos(0.5 * s0))
        return (t + shift) / self.q


class SegmentMap:
    """Periodic map ``phi(tau)`` that is flat (``phi' = 0``) at given break angles.

    For a wall that is only piecewise analytic in ``phi`` (the nozzle: its curvature
    jumps at the tangent points), every field on the mapped cap has a jump in a
    higher ``phi``-derivative along the whole line ``Phi = phi_k`` (the map
    ``Theta = theta_w theta / C(phi)`` carries the wall's kink into the interior), and
    Fourier collocation converges only like ``M^-2``.  Composing with a map whose
    derivative vanishes at the breaks hides the jump in a high ``tau``-derivative.

    Between consecutive breaks ``phi_k < phi_k+1`` (``tau_k < tau_k+1``) the map is
    ``phi = phi_k + (phi_k+1 - phi_k) psi(s)``, ``s = (tau - tau_k) / (tau_k+1 - tau_k)``,
    ``psi(s) = s - sin(2 pi s) / (2 pi)``, so that ``phi - phi_k ~ c (tau - tau_k)^3``
    with odd expansions about each break.  The ``tau``-lengths are chosen
    ``dtau_j ~ dphi_j^(1/3)``, which makes the cubic coefficient ``c`` equal on both
    sides: ``phi(tau)`` is then C^4, and a field whose second ``phi``-derivative jumps
    becomes C^4 in ``tau`` (interpolation error ~ ``M^-5`` instead of ``M^-2``).
    Derivatives use ``d/dphi = (1/phi'(tau)) d/dtau``; the nodes never sit on a break.

    A node very close to a break (where ``phi'`` is tiny) spoils the discrete system,
    so with ``n_nodes`` given the ``tau`` breaks are moved to the nearest midpoints
    between the :func:`fourier_nodes` of that grid.  The cubic coefficients then differ
    by ``O(h)`` across a break (a jump of size ``O(h)`` in the third derivative of
    ``phi(tau)``), which still leaves an ``O(M^-4)`` interpolation error.

    Args:
        breaks: break angles (radians), distinct modulo ``2 pi``, at least two.
            A mirror-symmetric set (``{-b} = {b}``) gives an odd map, so the mirror
            reduction keeps its meaning.
        n_nodes: optional number of Fourier nodes over ``2 pi`` (odd) the map is for.
    """

    def __init__(self, breaks, n_nodes=None):
        b = np.sort(np.mod(np.asarray(breaks, dtype=float) + np.pi, 2.0 * np.pi) - np.pi)
        if b.size < 2 or np.any(np.diff(b) <= 1e-9) or (b[0] + 2.0 * np.pi - b[-1]) <= 1e-9:
            raise ValueError("SegmentMap needs at least two distinct break angles")
        self.breaks = b
        dphi = np.diff(np.append(b, b[0] + 2.0 * np.pi))
        dtau = dphi ** (1.0 / 3.0)
        dtau *= 2.0 * np.pi / dtau.sum()
        tau_b = np.concatenate([[0.0], np.cumsum(dtau)[:-1]])
        self._dphi = dphi
        # Centre the tau breaks like the phi breaks: for a set symmetric about 0 both
        # means vanish, the tau breaks are symmetric too and the map is odd.
        tau_b = tau_b + float(np.mean(b) - np.mean(tau_b))
        if n_nodes is not None:
            h = 2.0 * np.pi / int(n_nodes)
            tau_b = -np.pi + h * np.round((tau_b + np.pi) / h)
            dtau = np.diff(np.append(tau_b, tau_b[0] + 2.0 * np.pi))
            if np.any(dtau < 1.5 * h):
                raise ValueError(f"SegmentMap: {n_nodes} nodes are too few for {b.size} segments")
        self._dtau = dtau
        self._tau_b = tau_b

    @property
    def tau_breaks(self):
        """The ``tau`` of the breaks (sorted like :attr:`breaks`)."""
        return self._tau_b.copy()

    identity = False
    flat_at_breaks = True  # phi' = 0 there: the discretisation weights rows by phi'

    @staticmethod
    def _psi(s):
        return s - np.sin(2.0 * np.pi * s) / (2.0 * np.pi)

    @staticmethod
    def _dpsi(s):
        return 1.0 - np.cos(2.0 * np.pi * s)

    def _locate(self, t, starts):
        # Segment index and the start of that segment, periodically.
        t0 = starts[0]
        tw = np.mod(t - t0, 2.0 * np.pi)
        k = np.searchsorted(starts - t0, tw, side="right") - 1
        k = np.clip(k, 0, starts.size - 1)
        return k, tw - (starts[k] - t0), t - (tw + t0)

    def phi(self, tau):
        tau = np.asarray(tau, dtype=float)
        k, local, shift = self._locate(tau, self._tau_b)
        s = local / self._dtau[k]
        return self.breaks[k] + self._dphi[k] * self._psi(s) + shift

    def dphi(self, tau):
        tau = np.asarray(tau, dtype=float)
        k, local, _ = self._locate(tau, self._tau_b)
        s = local / self._dtau[k]
        return self._dphi[k] / self._dtau[k] * self._dpsi(s)

    def tau(self, phi):
        phi = np.asarray(phi, dtype=float)
        k, local, shift = self._locate(phi, self.breaks)
        y = local / self._dphi[k]
        # Invert psi(s) = y on [0, 1]: bisection (monotone) then Newton polish.  Next to
        # a break s ~ y^(1/3), so tau is only accurate to ~ eps^(1/3) there; harmless,
        # since every field is flat in tau at a break.
        lo, hi = np.zeros_like(y), np.ones_like(y)
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            below = self._psi(mid) < y
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        s = 0.5 * (lo + hi)
        for _ in range(3):
            d = self._dpsi(s)
            ok = d > 1e-8
            s = np.where(ok, s - (self._psi(s) - y) / np.where(ok, d, 1.0), s)
        s = np.clip(s, 0.0, 1.0)
        return self._tau_b[k] + self._dtau[k] * s + shift


class WallMap:
    """Analytic map ``x -> xi`` of ``[-1, 1]`` onto ``[0, 1]`` clustering nodes at the wall.

    ``xi = 1 - (exp(gamma (1 - s)) - 1) / (exp(gamma) - 1)`` with ``s = (1 + x) / 2``:
    an entire function, ``xi(-1) = 0`` (pole), ``xi(1) = 1`` (wall), with the node
    spacing at the wall reduced by ``(exp(gamma) - 1) / gamma`` (and widened by
    ``gamma exp(gamma) / (exp(gamma) - 1)`` at the pole).  It resolves the layer a
    sharp corner of the section (p-norm with large p) puts along the wall.
    ``gamma = 0`` is the identity ``xi = s``.
    """


    def __init__(self, gamma=0.0):
        self.gamma = float(gamma)
        if not (self.gamma >= 0.0 and np.isfinite(self.gamma)):
            raise ValueError("WallMap needs gamma >= 0")

    def xi(self, x):
        s = 0.5 * (1.0 + np.asarray(x, dtype=float))
        g = self.gamma
        if g == 0.0:
            return s
        return 1.0 - np.expm1(g * (1.0 - s)) / np.expm1(g)

    def dxi(self, x):
        """``d xi / d x``."""
        s = 0.5 * (1.0 + np.asarray(x, dtype=float))
        g = self.gamma
        if g == 0.0:
            return np.full_like(s, 0.5)
        return 0.5 * g * np.exp(g * (1.0 - s)) / np.expm1(g)

    def x(self, xi):
        xi = np.asarray(xi, dtype=float)
        g = self.gamma
        if g == 0.0:
            return 2.0 * xi - 1.0
        s = 1.0 - np.log1p((1.0 - xi) * np.expm1(g)) / g
        return 2.0 * s - 1.0
