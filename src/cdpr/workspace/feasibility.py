"""Exact wrench feasibility of a cable robot, for any number of cables.

The wrenches that tensions lower ≤ T ≤ upper can produce form a zonotope in wrench space,
Z = W m + {Σ_k g_k t_k : |t_k| ≤ h_k}, with g_k the columns of the structure matrix W (d × n;
d = 3 planar, 6 spatial), m = (lower + upper)/2 and h = (upper − lower)/2. A wrench w lies in
Z exactly when, for every direction c, |c·(w − W m)| ≤ Σ_k |c·g_k| h_k; it suffices to take
the facet normals, which are the normals of the hyperplanes spanned by d − 1 generators: for
a 3-D zonotope the cross products g_i × g_j of pairs, in 6-D the null vectors of the C(n, 5)
quintuples (by QR). Shrinking every
cable's interval by s (lower + s ≤ T ≤ upper − s) shrinks each h_k by s, so the largest such s
(the tension margin; negative: the limits must widen by −s) is in closed form,

    s* = min_c (Σ_k |c·g_k| h_k − |c·(w − W m)|) / Σ_k |c·g_k|,

capped so that no cable's interval closes (s ≤ h_k), and the binding facet gives tensions
that reach it. This is the linear program max s s.t. W T = w, lower + s ≤ T ≤ upper − s,
solved exactly; the tests compare it with scipy's HiGHS on random robots. Unlike Pott's
improved closed form, it misses no feasible wrench. At a singular pose (rank W = d − 1) the
zonotope is flat: the normal of its hyperplane and the normals within it (of d − 2
generators and the hyperplane's normal: n × g_k in 3-D) are added, so a wrench out of it is
infeasible (a pose of lower rank still is, but its margin may be too large).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

from ..memory import TEMPORARY_BYTES

PARALLEL = 1e-12
"""|g_i × g_j| below PARALLEL |g_i||g_j| (3-D), or a diagonal entry of the generators' QR
below PARALLEL max |g_i| (6-D): they span no facet [-]."""


@dataclass(frozen=True)
class Margin:
    """Tension margin of wrenches, each over its own structure matrix.

    margin [N] (...,): the largest s with lower + s ≤ T ≤ upper − s for some T with W T = w
    (feasible: margin ≥ 0). tensions [N] (..., n): such tensions at the margin. singular
    (...,): rank W < d (σ_d/σ₁ below ``PARALLEL``)."""

    margin: np.ndarray
    tensions: np.ndarray
    singular: np.ndarray

    @property
    def feasible(self) -> np.ndarray:
        return self.margin >= 0.0


def _normals(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit candidate facet normals (..., K, d) and whether W is singular (...,)."""
    if W.shape[-2] != 3:
        return _normals_any(W)
    n = W.shape[-1]
    g = np.swapaxes(W, -1, -2)  # (..., n, 3)
    pairs = np.array(list(combinations(range(n), 2)))
    cross = np.cross(g[..., pairs[:, 0], :], g[..., pairs[:, 1], :])
    size = np.linalg.norm(g, axis=-1)
    scale = size[..., pairs[:, 0]] * size[..., pairs[:, 1]]
    length = np.linalg.norm(cross, axis=-1)
    usable = length > PARALLEL * scale
    cross = np.where(usable[..., None], cross / np.where(usable, length, 1.0)[..., None], 0.0)
    # the plane of a flat zonotope: the left singular vector of the smallest singular value
    u, sigma, _ = np.linalg.svd(W)
    plane = u[..., :, 2]
    singular = sigma[..., 2] <= PARALLEL * sigma[..., 0]
    in_plane = np.cross(plane[..., None, :], g)
    in_length = np.linalg.norm(in_plane, axis=-1)
    in_plane = in_plane / np.where(in_length > 0, in_length, 1.0)[..., None]
    in_plane = np.where(singular[..., None, None], in_plane, 0.0)
    return np.concatenate([cross, in_plane, plane[..., None, :]], axis=-2), singular


def _null_vectors(spans: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """The unit normal (..., K, d) of the hyperplane each (..., K, d − 1, d) set of vectors
    spans: the last column of Q in the complete (Householder) QR factorisation of their
    d × (d − 1) matrix, orthogonal to its columns: the SVD's last right singular vector to
    round-off (a test), and cheaper to compute. Zero where a vector lies within ``PARALLEL``
    × ``scale`` (..., K) of the span of those before it (a diagonal entry of R). A set whose
    earlier vectors are themselves nearly dependent can still give a vector (unpivoted QR
    does not reveal every rank deficiency): it is orthogonal to the whole set, and like any
    direction it bounds the margin from above, so it cannot lower the margin."""
    q, r = np.linalg.qr(np.swapaxes(spans, -1, -2), mode="complete")
    height = np.abs(np.diagonal(r, axis1=-2, axis2=-1)).min(axis=-1)
    usable = height > PARALLEL * scale
    return np.where(usable[..., None], q[..., :, -1], 0.0)


def _normals_any(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``_normals`` for d ≠ 3 (in 3-D the cross products are the same normals, faster)."""
    d, n = W.shape[-2:]
    g = np.swapaxes(W, -1, -2)  # (..., n, d)
    size = np.linalg.norm(g, axis=-1)
    subsets = np.array(list(combinations(range(n), d - 1)))
    facets = _null_vectors(g[..., subsets, :], size[..., subsets].max(axis=-1))
    u, sigma, _ = np.linalg.svd(W)
    plane = u[..., :, d - 1]
    singular = sigma[..., d - 1] <= PARALLEL * sigma[..., 0]
    inner = np.array(list(combinations(range(n), d - 2)))
    in_plane = np.zeros(W.shape[:-2] + (len(inner), d))
    if singular.any():  # the normals within a flat zonotope's hyperplane, where it is flat
        flat_g, flat_plane = g[singular], plane[singular]
        spans = np.concatenate(
            [flat_g[:, inner, :], np.broadcast_to(flat_plane[:, None, None, :],
                                                  (len(flat_g), len(inner), 1, d))], axis=-2,
        )  # fmt: skip
        scale = np.maximum(size[singular][:, inner].max(axis=-1), 1.0)
        in_plane[singular] = _null_vectors(spans, scale)
    return np.concatenate([facets, in_plane, plane[..., None, :]], axis=-2), singular


BLOCK_BYTES = TEMPORARY_BYTES
"""Bound on the temporaries of the wrenches evaluated at once [B]: the facet normals of n
cables in d dimensions number K = C(n, d − 1) + C(n, d − 2) + 1 (planar: n(n − 1)/2 + n + 1),
and each wrench holds about three K × n arrays (2 081 × 64 for 64 planar cables, 3.6 MB a
wrench), so a long path or a large grid is taken in blocks."""


def block_size(cables: int, dof: int = 3) -> int:
    """Wrenches of ``cables`` cables and ``dof`` rows whose temporaries fit in
    ``BLOCK_BYTES`` (≥ 1) [-]."""
    from math import comb

    normals = comb(cables, dof - 1) + comb(cables, dof - 2) + 1
    return max(1, BLOCK_BYTES // (8 * normals * (dof * cables + 8 * dof)))


FACET_CABLES = 12
"""Most cables whose 6-D margin is taken from the zonotope's facets: C(n, 5) + C(n, 4) normals
a wrench (1 287 at 12 cables, 8 million at 64); beyond, each wrench's linear program is solved
by HiGHS (``_margin_by_program``), as exact and slower for few cables [-]."""


def tension_margin(W, w, lower, upper, lower_rate=1.0, upper_rate=1.0) -> Margin:
    """The exact tension margin of wrench w [N, N·m] (..., d) over W (..., d, n) with
    per-cable limits lower, upper [N] (scalars or (..., n)).

    The margin s is the largest value with lower + α s ≤ T ≤ upper − β s for some T with
    W T = w, where α = lower_rate and β = upper_rate [-] (default 1: s is the distance of the
    tensions from their limits). For each facet normal c, with a = c·(w − W m),
    b = Σ_k c·g_k (α_k − β_k)/2, e = Σ_k |c·g_k| h_k and f = Σ_k |c·g_k| (α_k + β_k)/2, the
    condition |a − b s| ≤ e − f s is s ≤ min((e − a)/(f − b), (e + a)/(f + b)) (f > |b|).
    The wrenches are taken ``block_size`` at a time (each one's result is the same)."""
    W = np.asarray(W, dtype=float)
    d, n = W.shape[-2:]
    w = np.broadcast_to(np.asarray(w, dtype=float), W.shape[:-2] + (d,))
    shape = W.shape[:-2] + (n,)
    lower, upper, alpha, beta = (
        np.broadcast_to(np.asarray(v, dtype=float), shape)
        for v in (lower, upper, lower_rate, upper_rate)
    )
    count, block = int(np.prod(W.shape[:-2])), block_size(n, d)
    if d > 3 and n > FACET_CABLES:
        return _margin_by_program(W, w, lower, upper, alpha, beta)
    if count <= block:
        return _margin(W, w, lower, upper, alpha, beta)
    flat = [
        v.reshape((count,) + v.shape[-2:] if v is W else (count, v.shape[-1]))
        for v in (W, w, lower, upper, alpha, beta)
    ]
    parts = [_margin(*(v[k : k + block] for v in flat)) for k in range(0, count, block)]
    return Margin(
        np.concatenate([p.margin for p in parts]).reshape(W.shape[:-2]),
        np.concatenate([p.tensions for p in parts]).reshape(shape),
        np.concatenate([p.singular for p in parts]).reshape(W.shape[:-2]),
    )


def _margin_by_program(W, w, lower, upper, alpha, beta) -> Margin:
    """``tension_margin`` wrench by wrench as the linear program max s subject to W T = w,
    lower + α s ≤ T ≤ upper − β s, by scipy's HiGHS (for many cables in 6-D:
    ``FACET_CABLES``)."""
    from scipy.optimize import linprog

    d, n = W.shape[-2:]
    shape = W.shape[:-2]
    flat = [v.reshape(-1, *v.shape[len(shape) :]) for v in (W, w, lower, upper, alpha, beta)]
    margins, tensions = np.empty(len(flat[0])), np.full((len(flat[0]), n), np.nan)
    cost = np.zeros(n + 1)
    cost[-1] = -1.0
    for k, (Wk, wk, low, high, a, b) in enumerate(zip(*flat, strict=True)):
        bounds = np.vstack(
            [np.hstack([-np.eye(n), a[:, None]]), np.hstack([np.eye(n), b[:, None]])]
        )
        solved = linprog(
            cost, A_ub=bounds, b_ub=np.concatenate([-low, high]),
            A_eq=np.hstack([Wk, np.zeros((d, 1))]), b_eq=wk,
            bounds=[(None, None)] * n + [(None, ((high - low) / (a + b)).min())], method="highs",
        )  # fmt: skip
        if solved.status == 0:
            margins[k], tensions[k] = -solved.fun, solved.x[:n]
        else:  # no tensions at all: W T = w has no solution (a singular pose), or unbounded
            margins[k] = -np.inf
    sigma = np.linalg.svd(W, compute_uv=False)
    singular = sigma[..., d - 1] <= PARALLEL * sigma[..., 0]
    return Margin(margins.reshape(shape), tensions.reshape(shape + (n,)), singular)


def _margin(W, w, lower, upper, alpha, beta) -> Margin:
    """``tension_margin`` of arrays already broadcast to W's leading shape."""
    middle, half = (upper + lower) / 2, (upper - lower) / 2
    offset = w - np.einsum("...jk,...k->...j", W, middle)
    normals, singular = _normals(W)
    along = np.einsum("...cj,...jk->...ck", normals, W)  # c·g_k (..., K, n)
    reach = np.abs(along)
    a = np.einsum("...cj,...j->...c", normals, offset)
    b = (along * ((alpha - beta) / 2)[..., None, :]).sum(axis=-1)
    e = (reach * half[..., None, :]).sum(axis=-1)
    f = (reach * ((alpha + beta) / 2)[..., None, :]).sum(axis=-1)
    scale = np.abs(W).max(axis=(-1, -2)) * np.maximum(np.abs(upper).max(axis=-1), 1.0)
    flat = reach.sum(axis=-1) <= PARALLEL * reach.max(axis=(-1, -2))[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):
        plus = (e - a) / np.where(flat, 1.0, f - b)
        minus = (e + a) / np.where(flat, 1.0, f + b)
        # a flat direction (the normal of a flat zonotope) allows no wrench along it
        blocked = np.where(np.abs(a) > 1e-9 * scale[..., None], -np.inf, np.inf)
    plus, minus = np.where(flat, blocked, plus), np.where(flat, blocked, minus)
    bound = np.minimum(plus, minus)
    binding = np.argmin(bound, axis=-1)
    margin = np.take_along_axis(bound, binding[..., None], axis=-1)[..., 0]
    side = np.where(
        np.take_along_axis(plus, binding[..., None], axis=-1)[..., 0] <= margin, 1.0, -1.0
    )
    # no cable's interval may close: s ≤ (upper − lower)/(α + β)
    closing = ((upper - lower) / (alpha + beta)).min(axis=-1)
    closed = closing < margin
    margin = np.where(closed, closing, margin)
    low, high = lower + alpha * margin[..., None], upper - beta * margin[..., None]
    tensions = _tensions_at(W, w, low, high, normals, binding, side)
    if np.any(closed):
        tensions = _tensions_in_box(W, w, low, high, closed, tensions)
    return Margin(margin, tensions, singular)


def _tensions_in_box(W, w, low, high, which, tensions):
    """Tensions in [low, high] with W T = w where an interval has closed to a point (the
    wrench near the zonotope's centre; rare), by scipy's HiGHS."""
    from scipy.optimize import linprog

    d, n = W.shape[-2:]
    out = tensions.reshape(-1, n).copy()
    flat_W, flat_w = W.reshape(-1, d, n), w.reshape(-1, d)
    flat_low, flat_high = low.reshape(-1, n), high.reshape(-1, n)
    for p in np.flatnonzero(np.ravel(which)):
        box = np.column_stack([flat_low[p], np.maximum(flat_high[p], flat_low[p])])
        solved = linprog(np.zeros(n), A_eq=flat_W[p], b_eq=flat_w[p], bounds=box, method="highs")
        out[p] = solved.x if solved.status == 0 else np.nan
    return out.reshape(tensions.shape)


def _tensions_at(W, w, low, high, normals, binding, side):
    """Tensions on the binding facet of the zonotope of [low, high]: the cables off the
    facet's plane at a limit, the others from W T = w (exactly, by least squares on the
    columns in the plane, for the d − 1 or fewer that span the facet: all such wrenches at
    once; by bounded least squares, scipy's BVLS, where more lie in its plane)."""
    from scipy.optimize import lsq_linear

    d, n = W.shape[-2:]
    flat_W = W.reshape(-1, d, n)
    count = flat_W.shape[0]
    w, low, high = w.reshape(count, d), low.reshape(count, n), high.reshape(count, n)
    normals = normals.reshape(count, -1, d)
    binding, side = binding.reshape(count), side.reshape(count)
    out = np.full((count, n), np.nan)
    ok = np.flatnonzero(np.all(np.isfinite(low) & np.isfinite(high), axis=-1))
    W_ok, low, high = flat_W[ok], low[ok], high[ok]
    along = np.einsum("pj,pjk->pk", normals[ok, binding[ok]], W_ok)
    on_plane = np.abs(along) <= 1e-9 * np.abs(along).max(axis=-1, keepdims=True)
    t = np.where(side[ok, None] * along > 0, high, low)
    rest = w[ok] - np.einsum("pjk,pk->pj", W_ok, np.where(on_plane, 0.0, t))
    planar = on_plane.sum(axis=-1)
    few = np.flatnonzero((planar > 0) & (planar <= d - 1))
    if few.size:  # the least-squares solution on the plane's columns, zero elsewhere
        columns = np.where(on_plane[few, None, :], W_ok[few], 0.0)
        solved = np.einsum("pkj,pj->pk", np.linalg.pinv(columns), rest[few])
        t[few] = np.where(on_plane[few], solved, t[few])
    for p in np.flatnonzero(planar > d - 1):
        plane = on_plane[p]
        box = (low[p][plane], np.maximum(high[p][plane], low[p][plane]))
        t[p, plane] = lsq_linear(W_ok[p][:, plane], rest[p], bounds=box, method="bvls").x
    out[ok] = t
    return out.reshape(W.shape[:-2] + (n,))
