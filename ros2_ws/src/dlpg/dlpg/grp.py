"""Gaussian random paths (section III-A, eqs. 1-3), numpy only.

A GRP is a Gaussian process over time conditioned on anchor points
(s_i, x_i). The mean (eq. 2) interpolates the anchors; the covariance
(eq. 3) says how far sampled paths stray from it.

Leverage (the paper's ref. [21]): every point carries a leverage l in [0, 1]
and the leveraged kernel multiplies a squared-exponential (SE) kernel by
cos(pi/2 * |l - l'|). Test points have leverage 1. The mean uses leverage 1
for every anchor (so it passes through them); the covariance uses the
anchors' own leverages, so an anchor of leverage 1 pins the band and a lower
leverage widens it (Fig. 1b).

Periodic anchor sets (repeated gaits): the first anchor equals the last, so
only the first M-1 anchors are free. With ``period`` set, the SE kernel is
taken over the chord distance d = (P/pi) sin(pi |t - t'| / P), which equals
|t - t'| for small gaps, so the length scale keeps its meaning, and every
path (mean and samples) is smooth across the wrap at any repeat count.

Shapes: anchors are (J, M) for J joints and M anchor times; times are (M,).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: Added to the anchors' kernel diagonal: keeps the Cholesky factor stable
#: when anchors are dense relative to the length scale.
JITTER = 1e-8


def _sq_dist(a: np.ndarray, b: np.ndarray, period: float | None) -> np.ndarray:
    diff = np.asarray(a, float)[:, None] - np.asarray(b, float)[None, :]
    if period is None:
        return diff ** 2
    return (period / np.pi * np.sin(np.pi * diff / period)) ** 2


def se_kernel(a, b, length: float, gain: float = 1.0, period: float | None = None) -> np.ndarray:
    """Squared-exponential kernel matrix k(a_i, b_j) = gain exp(-d^2 / (2 length^2))."""
    return gain * np.exp(-_sq_dist(a, b, period) / (2.0 * length ** 2))


def se_kernel_dt(a, b, length: float, gain: float = 1.0, period: float | None = None) -> np.ndarray:
    """d k(a_i, b_j) / d a_i: the analytic derivative that gives the mean's velocity."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    diff = a[:, None] - b[None, :]
    k = se_kernel(a, b, length, gain, period)
    if period is None:
        dd2 = 2.0 * diff
    else:
        dd2 = period / np.pi * np.sin(2.0 * np.pi * diff / period)
    return -k * dd2 / (2.0 * length ** 2)


def leveraged_kernel(a, b, lev_a, lev_b, length: float, gain: float = 1.0,
                     period: float | None = None) -> np.ndarray:
    """SE kernel times cos(pi/2 |l_a - l_b|) of the two points' leverages."""
    lev_a = np.broadcast_to(np.asarray(lev_a, float), np.shape(a))
    lev_b = np.broadcast_to(np.asarray(lev_b, float), np.shape(b))
    lev = np.cos(0.5 * np.pi * np.abs(lev_a[:, None] - lev_b[None, :]))
    return se_kernel(a, b, length, gain, period) * lev


def anchor_times(n_anchors: int, duration: float, periodic: bool) -> np.ndarray:
    """The M anchor times over [0, duration]; for a periodic set, the M-1 free ones.

    Periodic: the M-th anchor (at t = duration) equals the first, so it is
    not a free parameter and not part of the returned times.
    """
    if n_anchors < 2:
        raise ValueError('a GRP needs at least 2 anchor points')
    t = np.linspace(0.0, duration, n_anchors)
    return t[:-1] if periodic else t


def grp_mean(t_test, s_anchor, x_anchor, length: float, period: float | None = None,
             jitter: float = JITTER) -> np.ndarray:
    """Eq. 2 with leverage 1 everywhere: mu = k(t, s) K_a^-1 x. x is (M,) or (J, M); returns (T,) or (J, T)."""
    x = np.asarray(x_anchor, float)
    alpha = _alpha(np.asarray(s_anchor, float), x, length, period, jitter)
    return alpha @ se_kernel(t_test, s_anchor, length, 1.0, period).T


def grp_mean_dt(t_test, s_anchor, x_anchor, length: float, period: float | None = None,
                jitter: float = JITTER) -> np.ndarray:
    """Time derivative of the mean (the velocity a tracking controller targets)."""
    x = np.asarray(x_anchor, float)
    alpha = _alpha(np.asarray(s_anchor, float), x, length, period, jitter)
    return alpha @ se_kernel_dt(t_test, s_anchor, length, 1.0, period).T


def _alpha(s, x, length, period, jitter):
    K = se_kernel(s, s, length, 1.0, period) + jitter * np.eye(len(s))
    L = np.linalg.cholesky(K)
    # K^-1 x^T for each joint (row of x)
    y = np.linalg.solve(L, np.atleast_2d(x).T)
    a = np.linalg.solve(L.T, y).T
    return a.reshape(x.shape)


def grp_cov(t_test, s_anchor, lev_anchor, length: float, gain: float = 1.0,
            period: float | None = None, jitter: float = JITTER) -> np.ndarray:
    """Eq. 3 with the leveraged kernel: K_test - k(t, s) K_a^-1 k(s, t).

    Test points have leverage 1; the anchors have ``lev_anchor`` (scalar or
    (M,)). Leverage 1 everywhere gives the plain GP posterior covariance.
    """
    t_test = np.asarray(t_test, float)
    s = np.asarray(s_anchor, float)
    lev = np.broadcast_to(np.asarray(lev_anchor, float), s.shape)
    K_tt = se_kernel(t_test, t_test, length, gain, period)
    if len(s) == 0:
        return K_tt
    K_ts = leveraged_kernel(t_test, s, 1.0, lev, length, gain, period)
    K_ss = leveraged_kernel(s, s, lev, lev, length, gain, period) + jitter * gain * np.eye(len(s))
    L = np.linalg.cholesky(K_ss)
    V = np.linalg.solve(L, K_ts.T)
    C = K_tt - V.T @ V
    return 0.5 * (C + C.T)


def psd_sqrt(C: np.ndarray, floor: float = 0.0) -> np.ndarray:
    """A factor A with A A^T = C (eigendecomposition; safe for rank-deficient C)."""
    w, U = np.linalg.eigh(0.5 * (C + C.T))
    return U * np.sqrt(np.clip(w, floor, None))


@lru_cache(maxsize=64)
def _cached_factor(kind: str, times: tuple, length: float, period, leverage: float) -> np.ndarray:
    t = np.array(times)
    if kind == 'prior':
        # Pinned at value 0, leverage 1: start and end (one point, t = 0, when periodic).
        s = np.array([0.0]) if period is not None else np.array([t[0], t[-1]])
        C = grp_cov(t, s, 1.0, length, 1.0, period)
    else:  # 'band': decoded anchors at one leverage, evaluated at the anchors themselves
        C = grp_cov(t, t, leverage, length, 1.0, period)
    A = psd_sqrt(C)
    A.setflags(write=False)
    return A


@dataclass(frozen=True)
class GRPSpace:
    """The anchor space shared by the prior, the policy and the rollouts.

    Anchors live in normalised units: joint value = offset + scale * u, with
    u = 0 the home pose that the prior p0 starts and ends at.
    """

    n_joints: int
    n_anchors: int          # M, counting the repeated last anchor of a periodic set
    duration: float         # s, one period (periodic) or the whole path
    periodic: bool
    length: float           # s, SE length scale

    @property
    def times(self) -> np.ndarray:
        """Free anchor times, (M-1,) periodic or (M,)."""
        return anchor_times(self.n_anchors, self.duration, self.periodic)

    @property
    def n_free(self) -> int:
        return len(self.times)

    @property
    def period(self) -> float | None:
        return self.duration if self.periodic else None

    @property
    def dim(self) -> int:
        """Size of tau, the policy's output: n_joints * n_free."""
        return self.n_joints * self.n_free

    def prior_factor(self) -> np.ndarray:
        """Factor of the prior p0's covariance at the free anchor times.

        p0 (Fig. 1c): a GRP pinned (leverage 1) at value 0 at the start and the
        end only. For a periodic set start and end are one point, t = 0.
        """
        return _cached_factor('prior', tuple(self.times), self.length, self.period, 1.0)

    def band_factor(self, leverage: float) -> np.ndarray:
        """Factor of the leveraged-GRP band around decoded anchors of one leverage.

        With every anchor at leverage l, the covariance at the anchors is
        sin^2(pi/2 (1 - l)) K_se: smooth noise, neighbours correlated, zero at l = 1.
        """
        return _cached_factor('band', tuple(self.times), self.length, self.period,
                              float(np.clip(leverage, 0.0, 1.0)))

    def sample_prior(self, rng: np.random.Generator, std: float, n: int = 1) -> np.ndarray:
        """n anchor sets (n, J, n_free) from p0, scaled by ``std``."""
        A = self.prior_factor()
        eps = rng.standard_normal((n, self.n_joints, A.shape[1]))
        return std * eps @ A.T

    def sample_band(self, rng: np.random.Generator, anchors: np.ndarray, std: float) -> np.ndarray:
        """One smooth sample around ``anchors`` (J, n_free) whose std at each anchor is ``std``."""
        lev = leverage_for_std(std)
        A = self.band_factor(lev)
        eps = rng.standard_normal((self.n_joints, A.shape[1]))
        return np.asarray(anchors, float) + eps @ A.T

    def path(self, anchors: np.ndarray, offset=0.0, scale=1.0) -> 'GRPath':
        """The mean path through normalised ``anchors`` (J, n_free), in joint units."""
        u = np.asarray(anchors, float).reshape(self.n_joints, self.n_free)
        x = np.asarray(offset, float).reshape(-1, 1) + np.asarray(scale, float).reshape(-1, 1) * u
        return GRPath(self.times, x, self.length, self.duration, self.periodic)


def leverage_for_std(std: float, gain: float = 1.0) -> float:
    """The anchor leverage whose band has standard deviation ``std`` at the anchors.

    Inverts std = sqrt(gain) sin(pi/2 (1 - l)); std >= sqrt(gain) gives l = 0.
    """
    r = float(np.clip(std / np.sqrt(gain), 0.0, 1.0))
    return 1.0 - 2.0 / np.pi * np.arcsin(r)


@dataclass(frozen=True)
class GRPath:
    """A mean path through anchors, evaluable at any time and rate.

    ``anchors`` (J, n_free) in joint units at ``times``; ``full_anchors()``
    adds the repeated last anchor of a periodic set. Beyond ``duration`` a
    periodic path repeats; a non-periodic one is held at its end value.
    """

    times: np.ndarray
    anchors: np.ndarray
    length: float
    duration: float
    periodic: bool

    @property
    def n_joints(self) -> int:
        return self.anchors.shape[0]

    def _t(self, t):
        t = np.atleast_1d(np.asarray(t, float))
        return np.mod(t, self.duration) if self.periodic else np.clip(t, 0.0, self.duration)

    def positions(self, t) -> np.ndarray:
        """(T, J) joint values at times t (s)."""
        return grp_mean(self._t(t), self.times, self.anchors, self.length,
                        self.duration if self.periodic else None).T

    def velocities(self, t) -> np.ndarray:
        """(T, J) analytic time derivative of the mean (0 where a non-periodic path is held)."""
        tt = np.atleast_1d(np.asarray(t, float))
        v = grp_mean_dt(self._t(tt), self.times, self.anchors, self.length,
                        self.duration if self.periodic else None).T
        if not self.periodic:
            v[(tt < 0) | (tt > self.duration)] = 0.0
        return v

    def sample(self, rate: float, repeats: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """(times, positions) at ``rate`` Hz over ``repeats`` periods, both ends included."""
        n = int(round(self.duration * repeats * rate))
        t = np.arange(n + 1) / rate
        return t, self.positions(t)

    def full_anchors(self) -> tuple[np.ndarray, np.ndarray]:
        """(times (M,), anchors (J, M)); for a periodic set the last equals the first."""
        if not self.periodic:
            return self.times, self.anchors
        return (np.append(self.times, self.duration),
                np.concatenate([self.anchors, self.anchors[:, :1]], axis=1))
