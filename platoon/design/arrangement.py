"""Planar arrangement of polylines: the geometry behind the parameter-space D-stable region.

`platoon.design.region` maps the D-contour into the (kP, kD) plane as polylines and straight
lines; this module cuts them into the cells of their arrangement. `split_at_crossings` splits
every polyline at every crossing with every other (and itself) into `Edge` objects between
shared vertices (`Nodes`, merged to a tolerance relative to their magnitude, because the first
window can be 1e6 times larger than the set it has to resolve); `chain` joins the edges that
bound a region into closed loops; `loops_contain` is the even-odd point-in-region test;
`clip_line` cuts a line a0 + b x + c y = 0 to a box. Nothing here knows about poles.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

def clip_line(line, box):
    """Segment of the line a0 + b kP + c kD = 0 inside box (kp0, kp1, kd0, kd1), or None."""
    a0, b, c = line
    nrm = b * b + c * c
    if nrm == 0.0:
        return None
    p0 = np.array([-a0 * b / nrm, -a0 * c / nrm])
    d = np.array([-c, b]) / math.sqrt(nrm)
    lo, hi = -np.inf, np.inf
    for axis, (mn, mx) in enumerate(((box[0], box[1]), (box[2], box[3]))):
        if abs(d[axis]) < 1e-300:
            if not (mn <= p0[axis] <= mx):
                return None
            continue
        t1, t2 = (mn - p0[axis]) / d[axis], (mx - p0[axis]) / d[axis]
        lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
    if not lo < hi:
        return None
    return np.array([p0 + lo * d, p0 + hi * d])


def seg_intersections(P, Q, same: bool, eps: float = 1e-9):
    """All crossings of polylines P and Q: arrays (i, t, j, u) with point P[i] + t (P[i+1] - P[i])."""
    p, r = P[:-1], np.diff(P, axis=0)
    q, sv = Q[:-1], np.diff(Q, axis=0)
    rxs = r[:, None, 0] * sv[None, :, 1] - r[:, None, 1] * sv[None, :, 0]
    qp = q[None, :, :] - p[:, None, :]
    with np.errstate(all="ignore"):
        t = (qp[..., 0] * sv[None, :, 1] - qp[..., 1] * sv[None, :, 0]) / rxs
        u = (qp[..., 0] * r[:, None, 1] - qp[..., 1] * r[:, None, 0]) / rxs
    hit = (np.abs(rxs) > 0) & (t >= -eps) & (t <= 1 + eps) & (u >= -eps) & (u <= 1 + eps)
    if same:
        ii, jj = np.meshgrid(np.arange(len(p)), np.arange(len(q)), indexing="ij")
        hit &= jj > ii + 1
    i, j = np.nonzero(hit)
    return i, np.clip(t[i, j], 0, 1), j, np.clip(u[i, j], 0, 1)


class Nodes:
    """Arrangement vertices, merged when they coincide to ~1e-10 of their own magnitude.

    Tolerances are local (relative to the point, plus a tiny share of the window) because the
    first-pass window can be 1e6 times larger than the D-stable set it has to resolve.
    """

    def __init__(self, floor: float):
        self.pts: list[np.ndarray] = []
        self.floor = floor

    def add(self, pt) -> int:
        pt = np.asarray(pt, dtype=float)
        tol = 1e-10 * np.abs(pt).max() + self.floor
        for k, q in enumerate(self.pts):
            if abs(q[0] - pt[0]) <= tol and abs(q[1] - pt[1]) <= tol:
                return k
        self.pts.append(pt)
        return len(self.pts) - 1


@dataclass(frozen=True)
class Edge:
    pts: np.ndarray
    a: int
    b: int
    owner: str


def split_at_crossings(polys: list[tuple[str, np.ndarray]], box):
    """Split every polyline at every crossing; returns edges between shared node ids."""
    span = np.array([box[1] - box[0], box[3] - box[2]])
    nodes = Nodes(1e-14 * float(span.max()))
    marks: list[list[tuple[float, int]]] = [[] for _ in polys]
    for a in range(len(polys)):
        for b in range(a, len(polys)):
            i, t, j, u = seg_intersections(polys[a][1], polys[b][1], a == b)
            P = polys[a][1]
            for ii, tt, jj, uu in zip(i, t, j, u):
                pt = P[ii] + tt * (P[ii + 1] - P[ii])
                k = nodes.add(pt)
                marks[a].append((ii + tt, k))
                marks[b].append((jj + uu, k))
    # Snap dangling ends that lie on another curve (the complex curves end on the real-root lines
    # at the double-root point, which floating-point crossing tests can just miss).
    for a, (_, P) in enumerate(polys):
        for end, par in ((P[0], 0.0), (P[-1], len(P) - 1.0)):
            for b, (_, Q) in enumerate(polys):
                if b == a:
                    continue
                d = np.diff(Q, axis=0)
                L2 = (d ** 2).sum(axis=1)
                w = np.clip(((end - Q[:-1]) * d).sum(axis=1) / np.where(L2 > 0, L2, 1), 0, 1)
                proj = Q[:-1] + w[:, None] * d
                gap = np.abs(proj - end).max(axis=1) / (np.abs(end).max() + 1e-12 * float(span.max()))
                m = int(np.argmin(gap))
                if gap[m] < 1e-8:
                    k = nodes.add(proj[m])
                    marks[a].append((par, k))
                    marks[b].append((m + w[m], k))
    edges: list[Edge] = []
    for a, (owner, P) in enumerate(polys):
        ms = marks[a] + [(0.0, nodes.add(P[0])), (len(P) - 1.0, nodes.add(P[-1]))]
        ms.sort()
        for (p0, k0), (p1, k1) in zip(ms[:-1], ms[1:]):
            if p1 - p0 < 1e-12:
                continue
            i0, i1 = int(math.floor(p0)), int(math.ceil(p1))
            inner = [P[i] for i in range(i0 + 1, i1) if p0 < i < p1]
            pts = np.array([nodes.pts[k0]] + inner + [nodes.pts[k1]])
            if k0 == k1 and len(pts) < 3:
                continue
            edges.append(Edge(pts, k0, k1, owner))
    return edges, nodes


def midpoint(pts: np.ndarray):
    seg = np.diff(pts, axis=0)
    L = np.hypot(seg[:, 0], seg[:, 1])
    tot = L.sum()
    c = np.cumsum(L)
    i = int(np.searchsorted(c, 0.5 * tot))
    i = min(i, len(L) - 1)
    f = (0.5 * tot - (c[i] - L[i])) / L[i] if L[i] > 0 else 0.0
    return pts[i] + f * seg[i], seg[i] / (L[i] if L[i] > 0 else 1.0), tot


def in_box(pts, box, rel=1e-9):
    sx, sy = rel * (box[1] - box[0]), rel * (box[3] - box[2])
    return ((pts[..., 0] >= box[0] - sx) & (pts[..., 0] <= box[1] + sx)
            & (pts[..., 1] >= box[2] - sy) & (pts[..., 1] <= box[3] + sy))


def loops_contain(loops, kp, kd) -> np.ndarray:
    """Even-odd point-in-region test against all boundary loops (vectorised over edges)."""
    x, y = np.broadcast_arrays(np.asarray(kp, dtype=float), np.asarray(kd, dtype=float))
    shape = x.shape
    x, y = x.ravel(), y.ravel()
    inside = np.zeros(x.shape, dtype=bool)
    if not loops:
        return inside.reshape(shape)
    segs = np.concatenate([np.stack([L[:-1], L[1:]], axis=1) for L in loops])
    x0, y0, x1, y1 = segs[:, 0, 0], segs[:, 0, 1], segs[:, 1, 0], segs[:, 1, 1]
    dy = np.where(y1 != y0, y1 - y0, 1.0)
    step = max(1, 2_000_000 // len(segs))
    for i0 in range(0, len(x), step):
        xs, ys = x[i0:i0 + step, None], y[i0:i0 + step, None]
        cond = (y0 > ys) != (y1 > ys)
        xc = x0 + (ys - y0) * (x1 - x0) / dy
        inside[i0:i0 + step] = (np.count_nonzero(cond & (xs < xc), axis=1) % 2) == 1
    return inside.reshape(shape)


def runs(mask):
    idx = np.flatnonzero(mask)
    if len(idx) == 0:
        return []
    return np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)


def chain(edges: list[Edge]):
    out_by_node: dict[int, list[int]] = {}
    for k, e in enumerate(edges):
        out_by_node.setdefault(e.a, []).append(k)
    used = [False] * len(edges)
    loops, closed = [], True
    for k0 in range(len(edges)):
        if used[k0]:
            continue
        used[k0] = True
        parts = [edges[k0].pts]
        start, cur = edges[k0].a, edges[k0].b
        while cur != start:
            nxt = [k for k in out_by_node.get(cur, []) if not used[k]]
            if not nxt:
                closed = False
                break
            used[nxt[0]] = True
            parts.append(edges[nxt[0]].pts[1:])
            cur = edges[nxt[0]].b
        loop = np.concatenate(parts)
        if cur == start:
            loop[-1] = loop[0]
        area = 0.5 * float(np.sum(loop[:-1, 0] * loop[1:, 1] - loop[1:, 0] * loop[:-1, 1]))
        if len(loop) >= 4 and abs(area) > 0:
            loops.append(loop)
    return loops, closed


__all__ = ["clip_line", "seg_intersections", "Nodes", "Edge", "split_at_crossings", "midpoint", "in_box",
           "loops_contain", "runs", "chain"]
