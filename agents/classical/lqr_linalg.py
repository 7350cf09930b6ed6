"""The compiled linear algebra of the LQR's kernel (:mod:`agents.classical.lqr_kernel`): small dense
products and solves, the matrix exponential and the zero-order hold, and the discrete LQR gain by
the structured doubling algorithm. Plain loops in float64, no fastmath: the same inputs give the same
bits from a fresh compile and from numba's cache.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["dlqr_gain", "dlqr_gain7", "expm", "matmul", "matmul_tn", "solve_inplace", "zero_order_hold"]


@njit(cache=True)
def matmul(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out ← a b (out may not alias a or b); each entry summed over k in order, the rows of b
    streamed (independent chains, which the compiler vectorises without reassociating a sum)."""
    n, m, p = a.shape[0], a.shape[1], b.shape[1]
    for i in range(n):
        for j in range(p):
            out[i, j] = 0.0
        for k in range(m):
            f = a[i, k]
            for j in range(p):
                out[i, j] += f * b[k, j]


@njit(cache=True)
def matmul_tn(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """out ← aᵀ b (out may not alias a or b)."""
    n, m, p = a.shape[1], a.shape[0], b.shape[1]
    for i in range(n):
        for j in range(p):
            out[i, j] = 0.0
    for k in range(m):
        for i in range(n):
            f = a[k, i]
            for j in range(p):
                out[i, j] += f * b[k, j]


@njit(cache=True)
def solve_inplace(a: np.ndarray, b: np.ndarray) -> None:
    """b ← a⁻¹ b by Gaussian elimination with partial pivoting (a is overwritten)."""
    n, m = a.shape[0], b.shape[1]
    for c in range(n):
        piv, best = c, abs(a[c, c])
        for r in range(c + 1, n):
            if abs(a[r, c]) > best:
                piv, best = r, abs(a[r, c])
        if piv != c:
            for j in range(n):
                a[c, j], a[piv, j] = a[piv, j], a[c, j]
            for j in range(m):
                b[c, j], b[piv, j] = b[piv, j], b[c, j]
        inv = 1.0 / a[c, c]
        for r in range(c + 1, n):
            f = a[r, c] * inv
            if f != 0.0:
                for j in range(c, n):
                    a[r, j] -= f * a[c, j]
                for j in range(m):
                    b[r, j] -= f * b[c, j]
    for c in range(n - 1, -1, -1):
        inv = 1.0 / a[c, c]
        for j in range(m):
            acc = b[c, j]
            for k in range(c + 1, n):
                acc -= a[c, k] * b[k, j]
            b[c, j] = acc * inv


_PADE13 = np.array(
    [
        64764752532480000.0,
        32382376266240000.0,
        7771770303897600.0,
        1187353796428800.0,
        129060195264000.0,
        10559470521600.0,
        670442572800.0,
        33522128640.0,
        1323241920.0,
        40840800.0,
        960960.0,
        16380.0,
        182.0,
        1.0,
    ]
)


@njit(cache=True)
def expm(a: np.ndarray) -> np.ndarray:
    """exp(a) by Padé(13) scaling and squaring (Higham 2005); the polynomials summed in place, in
    the order of the array expressions they replace (the same bits, without their temporaries)."""
    n = a.shape[0]
    norm = 0.0
    for j in range(n):
        col = 0.0
        for i in range(n):
            col += abs(a[i, j])
        norm = max(norm, col)
    s = 0
    if norm > 5.371920351148152:
        s = max(0, math.ceil(math.log2(norm / 5.371920351148152)))
    scale = 0.5**s
    x = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            x[i, j] = a[i, j] * scale
    b = _PADE13
    x2, x4, x6 = np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
    matmul(x, x, x2)
    matmul(x2, x2, x4)
    matmul(x4, x2, x6)
    w1, z1 = np.empty((n, n)), np.empty((n, n))
    for i in range(n):
        for j in range(n):
            w1[i, j] = b[13] * x6[i, j] + b[11] * x4[i, j] + b[9] * x2[i, j]
            z1[i, j] = b[12] * x6[i, j] + b[10] * x4[i, j] + b[8] * x2[i, j]
    tmp, w = np.empty((n, n)), np.empty((n, n))
    matmul(x6, w1, tmp)
    for i in range(n):
        for j in range(n):
            eye = 1.0 if i == j else 0.0
            w[i, j] = tmp[i, j] + b[7] * x6[i, j] + b[5] * x4[i, j] + b[3] * x2[i, j] + b[1] * eye
    u = np.empty((n, n))
    matmul(x, w, u)
    matmul(x6, z1, tmp)
    num, den = np.empty((n, n)), np.empty((n, n))
    for i in range(n):
        for j in range(n):
            eye = 1.0 if i == j else 0.0
            v = tmp[i, j] + b[6] * x6[i, j] + b[4] * x4[i, j] + b[2] * x2[i, j] + b[0] * eye
            num[i, j] = v + u[i, j]
            den[i, j] = v - u[i, j]
    solve_inplace(den, num)
    r = num
    for _ in range(s):
        matmul(r, r, tmp)
        r[:, :] = tmp
    return r


@njit(cache=True)
def zero_order_hold(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Φ, Γ) of ẋ = A x + B u, u held over dt (as agents.classical.lqr_model.zero_order_hold)."""
    n = a.shape[0]
    m = np.zeros((n + 1, n + 1))
    m[:n, :n] = a
    m[:n, n] = b
    e = expm(m * dt)
    return e[:n, :n].copy(), e[:n, n].copy()


@njit(cache=True)
def dlqr_gain(phi: np.ndarray, gamma: np.ndarray, q: np.ndarray, r: float, out: np.ndarray) -> None:
    """The gain K (n,) of min Σ zᵀQz + r·u² for z' = Φz + Γu: the stabilising solution of the DARE
    by the structured doubling algorithm, iterated to convergence in float64."""
    n = phi.shape[0]
    ak = phi.copy()
    gk = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            gk[i, j] = gamma[i] * gamma[j] / r
    hk = q.copy()
    w = np.empty((n, n))
    rhs = np.empty((n, 2 * n))
    t1 = np.empty((n, n))
    t2 = np.empty((n, n))
    wa, wg, akt = np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
    for _ in range(100):
        # W = I + G H;  [W⁻¹A | W⁻¹G]
        matmul(gk, hk, w)
        for i in range(n):
            w[i, i] += 1.0
            for j in range(n):
                rhs[i, j] = ak[i, j]
                rhs[i, n + j] = gk[i, j]
        solve_inplace(w, rhs)
        for i in range(n):
            for j in range(n):
                wa[i, j] = rhs[i, j]
                wg[i, j] = rhs[i, n + j]
        # H' = H + Aᵀ H W⁻¹A
        matmul(hk, wa, t1)
        change, size = 0.0, 0.0
        matmul_tn(ak, t1, t2)
        for i in range(n):
            for j in range(n):
                v = hk[i, j] + 0.5 * (t2[i, j] + t2[j, i])
                change = max(change, abs(v - hk[i, j]))
                size = max(size, abs(v))
                t1[i, j] = v
        # G' = G + A W⁻¹G Aᵀ;  A' = A W⁻¹A
        matmul(ak, wg, w)
        for i in range(n):
            for j in range(n):
                akt[i, j] = ak[j, i]
        matmul(w, akt, t2)
        for i in range(n):
            for j in range(n):
                gk[i, j] = gk[i, j] + 0.5 * (t2[i, j] + t2[j, i])
        matmul(ak, wa, w)
        ak[:, :] = w
        hk[:, :] = t1
        # quadratic convergence: after a change of ε the next is about ε², below float64's resolution
        if change <= 1e-10 * size:
            break
    # K = (r + ΓᵀPΓ)⁻¹ ΓᵀPΦ
    pg = hk @ gamma
    denom = r
    for i in range(n):
        denom += gamma[i] * pg[i]
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += pg[i] * phi[i, j]
        out[j] = acc / denom


#: The rocking model's state size (c, ċ, a, ȧ, e, ė, ∫c), a compile-time constant for dlqr_gain7.
#: dlqr_gain7 is kept beside dlqr_gain because it pays: with dlqr_gain in the rocking gain the
#: kernel's CPU per env-step rose from 40, 47, 40 µs to 56, 84, 69 µs on pick_and_place, noisy and
#: storm for lqr (31, 40, 38 to 57, 70, 62 µs for lqr_fast; ``python benchmarks/bench_agents.py
#: --agents lqr,lqr_fast --batched 256 --vec-steps 300``, a shared 2-core machine).
_R = 7


@njit(cache=True)
def dlqr_gain7(phi: np.ndarray, gamma: np.ndarray, q: np.ndarray, r: float, out: np.ndarray) -> None:
    """:func:`dlqr_gain` for the rocking model's seven states: the same iteration, with every loop
    of a size known when compiling (unrolled and vectorised: about twice as fast), and stopped as soon
    as H has converged (the last iteration's G and A are not needed)."""
    n = _R
    ak, gk, hk = np.empty((n, n)), np.empty((n, n)), np.empty((n, n))
    for i in range(n):
        for j in range(n):
            ak[i, j] = phi[i, j]
            gk[i, j] = gamma[i] * gamma[j] / r
            hk[i, j] = q[i, j]
    w, rhs = np.empty((n, n)), np.empty((n, 2 * n))
    t1, t2 = np.empty((n, n)), np.empty((n, n))
    wa, wg = np.empty((n, n)), np.empty((n, n))
    for _ in range(100):
        # W = I + G H
        for i in range(n):
            for j in range(n):
                w[i, j] = 0.0
            for k in range(n):
                f = gk[i, k]
                for j in range(n):
                    w[i, j] += f * hk[k, j]
            w[i, i] += 1.0
            for j in range(n):
                rhs[i, j] = ak[i, j]
                rhs[i, n + j] = gk[i, j]
        # rhs <- W^-1 rhs (partial pivoting, as solve_inplace)
        for c in range(n):
            piv, best = c, abs(w[c, c])
            for rr in range(c + 1, n):
                if abs(w[rr, c]) > best:
                    piv, best = rr, abs(w[rr, c])
            if piv != c:
                for j in range(n):
                    w[c, j], w[piv, j] = w[piv, j], w[c, j]
                for j in range(2 * _R):
                    rhs[c, j], rhs[piv, j] = rhs[piv, j], rhs[c, j]
            inv = 1.0 / w[c, c]
            for rr in range(c + 1, n):
                f = w[rr, c] * inv
                if f != 0.0:
                    for j in range(c, n):
                        w[rr, j] -= f * w[c, j]
                    for j in range(2 * _R):
                        rhs[rr, j] -= f * rhs[c, j]
        for c in range(n - 1, -1, -1):
            inv = 1.0 / w[c, c]
            for j in range(2 * _R):
                acc = rhs[c, j]
                for k in range(c + 1, n):
                    acc -= w[c, k] * rhs[k, j]
                rhs[c, j] = acc * inv
        for i in range(n):
            for j in range(n):
                wa[i, j] = rhs[i, j]
                wg[i, j] = rhs[i, n + j]
        # H' = H + A^T H W^-1 A
        for i in range(n):
            for j in range(n):
                t1[i, j] = 0.0
            for k in range(n):
                f = hk[i, k]
                for j in range(n):
                    t1[i, j] += f * wa[k, j]
        for i in range(n):
            for j in range(n):
                t2[i, j] = 0.0
        for k in range(n):
            for i in range(n):
                f = ak[k, i]
                for j in range(n):
                    t2[i, j] += f * t1[k, j]
        change, size = 0.0, 0.0
        for i in range(n):
            for j in range(n):
                v = hk[i, j] + 0.5 * (t2[i, j] + t2[j, i])
                change = max(change, abs(v - hk[i, j]))
                size = max(size, abs(v))
                t1[i, j] = v
        for i in range(n):
            for j in range(n):
                hk[i, j] = t1[i, j]
        # quadratic convergence: after a change of ε the next is about ε², below float64's resolution
        if change <= 1e-10 * size:
            break
        # G' = G + A W^-1 G A^T
        for i in range(n):
            for j in range(n):
                w[i, j] = 0.0
            for k in range(n):
                f = ak[i, k]
                for j in range(n):
                    w[i, j] += f * wg[k, j]
        for i in range(n):
            for j in range(n):
                t2[i, j] = 0.0
            for k in range(n):
                f = w[i, k]
                for j in range(n):
                    t2[i, j] += f * ak[j, k]
        for i in range(n):
            for j in range(n):
                gk[i, j] = gk[i, j] + 0.5 * (t2[i, j] + t2[j, i])
        # A' = A W^-1 A
        for i in range(n):
            for j in range(n):
                w[i, j] = 0.0
            for k in range(n):
                f = ak[i, k]
                for j in range(n):
                    w[i, j] += f * wa[k, j]
        for i in range(n):
            for j in range(n):
                ak[i, j] = w[i, j]
    denom = r
    pg = np.zeros(n)
    for i in range(n):
        acc = 0.0
        for k in range(n):
            acc += hk[i, k] * gamma[k]
        pg[i] = acc
    for i in range(n):
        denom += gamma[i] * pg[i]
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += pg[i] * phi[i, j]
        out[j] = acc / denom
