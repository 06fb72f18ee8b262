"""The heading-error model of ``enhanced`` mode, and reverse-USBL re-resolution.

Neither is in the paper (Liu et al. 2024 treat the heading error as one fixed
angle, eq. 25-26, and use a surface USBL, eq. 15-16); both are navd additions.

**Heading error (H1).** A magnetic heading is wrong by the vehicle's deviation,
a function of the heading itself (hard and soft iron: first and second
harmonics), plus a part that does not depend on heading (declination error,
mounting, a slow drift with location and time)::

    δψ(ψ) = b0 + a1 sin ψ + b1 cos ψ + a2 sin 2ψ + b2 cos 2ψ = f(ψ) · β     (H1)

with ``β = [b0 a1 b1 a2 b2]`` and the basis ``f(ψ) = [1, sin ψ, cos ψ, sin 2ψ,
cos 2ψ]``. ψ is the IMU's own heading (the only one the filter has), so ``f``
is known and δψ is linear in β: the Jacobian of anything that depends on δψ
with respect to β is its derivative with respect to δψ times ``f`` (H2).

**Reverse-USBL re-resolution (H3).** In reverse mode the vehicle's X150 resolves
the beacon's position relative to itself, ``r``, with its own AHRS heading
``ψ_used`` (reported in the ACOFIX header). Its heading error rotates ``r``
about the vehicle: ``r = R2(ψ_used - ψ_true) r_true``. Rotating by navd's
corrected heading ``ψ_c = ψ_IMU - δψ(ψ_IMU)`` instead gives
``r_c = R2(ψ_c - ψ_used) r`` and the head at ``beacon - r_c``; the X150's heading
error drops out and navd's own remains, which makes the fix depend on β:
``∂(beacon - r_c)/∂δψ = -J r_c`` with ``J = [[0, -1], [1, 0]]`` (R2' = J R2,
``∂ψ_c/∂δψ = -1``), so the USBL rows of H gain ``-J r f(ψ)`` (H4), evaluated
at the estimate, ``r = beacon - p̂`` (the lever arm turns with the heading too,
so this is the whole derivative); ``enhanced`` uses H4 only with
``FusionConfig.reverse_heading_jacobian``.

With one beacon, a heading error common to the dead reckoning and the
re-resolved fixes turns the whole solution rigidly about the beacon, which no
fix can see: in reverse mode δψ is unobservable and stays at what the IMU and
the prior say (an EKF that let these fixes move β would gain spurious heading
information from its linearisation, as EKF-SLAM does, so ``enhanced`` treats β
as consider states of a reverse fix). What re-resolution buys is that the X150's
compass error is replaced by navd's own: position error ≈ range × navd's
heading error instead of range × the X150's.
"""

from __future__ import annotations

import math

import numpy as np

N_BIAS = 5
"""Number of heading-error states β (H1)."""

Basis = tuple[float, float, float, float, float]
UsblLin = tuple[tuple[float, float], Basis, np.ndarray]
"""A reverse fix's heading dependence: (beacon north/east, f(ψ_IMU), β it was formed
with), see H3-H4."""


def basis_cs(c: float, s: float) -> Basis:
    """``f(ψ)`` of (H1) from ``cos ψ`` and ``sin ψ`` (no trigonometry)."""
    return (1.0, s, c, 2.0 * s * c, c * c - s * s)


def basis(psi: float) -> Basis:
    """``f(ψ) = [1, sin ψ, cos ψ, sin 2ψ, cos 2ψ]`` of (H1)."""
    return basis_cs(math.cos(psi), math.sin(psi))


def segment_basis(seg: list[float], empty: Basis) -> Basis:
    """``f`` at the mean heading of a motion segment (``models.Seg``).

    ``A[0][0] = Σ cψ cθ Δt`` and ``A[1][0] = Σ sψ cθ Δt`` (eq. 8), so their
    direction is the heading held over the segment (its mean through a turn;
    the deviation changes by well under 0.1° over the 0.125 s between DVL
    updates). An empty segment has no heading: it gets ``empty``.
    """
    a, b = seg[0], seg[3]
    r = math.hypot(a, b)
    if r <= 0.0:
        return empty
    return basis_cs(a / r, b / r)


def heading_error(beta: list[float] | tuple[float, ...], f: Basis) -> float:
    """δψ = f · β of (H1) (rad); ``beta`` the five heading-error states."""
    return (beta[0] * f[0] + beta[1] * f[1] + beta[2] * f[2] + beta[3] * f[3]
            + beta[4] * f[4])


def combine(P: list[list[float]], i0: int, f: Basis, rows: int) -> list[float]:
    """``P[r][i0:i0+5] · f`` for r < ``rows``: covariances of the states with δψ (H2)."""
    f0, f1, f2, f3, f4 = f
    out = []
    for r in range(rows):
        p = P[r]
        out.append(p[i0] * f0 + p[i0 + 1] * f1 + p[i0 + 2] * f2 + p[i0 + 3] * f3
                   + p[i0 + 4] * f4)
    return out


def heading_error_var(P: list[list[float]], i0: int, f: Basis) -> float:
    """``f^T P_ββ f``: the variance of δψ(ψ) (rad²), β at ``P[i0:i0+5, i0:i0+5]``."""
    c = combine(P[i0:i0 + N_BIAS], i0, f, N_BIAS)
    return c[0] * f[0] + c[1] * f[1] + c[2] * f[2] + c[3] * f[3] + c[4] * f[4]


def reresolve(rel_ne: tuple[float, float], heading_nav: float, heading_used: float,
              ) -> tuple[float, float]:
    """(H3): ``r_c = R2(ψ_c - ψ_used) r``, the beacon-minus-head vector (north, east, m)
    rotated from the X150's heading ``heading_used`` to navd's ``heading_nav`` (rad)."""
    th = heading_nav - heading_used
    c, s = math.cos(th), math.sin(th)
    rn, re = rel_ne
    return c * rn - s * re, s * rn + c * re


def reverse_fix(z: tuple[float, float], position_ned: tuple[float, ...],
                beacon_ned: tuple[float, ...], heading_used: float, heading_nav: float,
                ) -> tuple[tuple[float, float], tuple[float, float]]:
    """A reverse fix re-resolved with navd's heading (H3).

    Args:
        z: the fix as given after eq. (15) (north, east), m.
        position_ned: the head position the device's resolution gave, NED (m).
        beacon_ned: the surveyed beacon, NED (m).
        heading_used: the device's heading for that resolution (rad).
        heading_nav: navd's corrected heading ``ψ_c`` at the fix (rad).

    Returns:
        (z re-resolved, ``r_c`` beacon minus head), both (north, east) in m. Eq.
        (15) is a shift by the lever arm, so moving the head moves z as much.
    """
    bn, be = beacon_ned[0], beacon_ned[1]
    pn, pe = position_ned[0], position_ned[1]
    rn, re = reresolve((bn - pn, be - pe), heading_nav, heading_used)
    return (z[0] + bn - rn - pn, z[1] + be - re - pe), (rn, re)


def usbl_bias_rows(rel: tuple[float, float], f: Basis) -> tuple[list[float], list[float]]:
    """(H4): the β columns of the USBL rows of H, ``-J r f^T`` (shape 2 x 5).

    ``-J r = (r_e, -r_n)`` with ``r = (r_n, r_e)`` the beacon minus the estimated
    position (m).
    """
    rn, re = rel
    return [re * v for v in f], [-rn * v for v in f]
