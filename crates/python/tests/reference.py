"""Plain-Python references of the tile coder and the learners, written from model.md §3 and §4 and
docs/decisions.md (exact offsets, summation in 4 partial sums, the update arithmetic), to check
the bindings' numbers bit for bit against an implementation that shares no code with them."""

from __future__ import annotations

import math


def displacement(n_grids: int, d: int) -> list[int]:
    """The first d odd integers coprime with n_grids."""
    out, k = [], 1
    while len(out) < d:
        if math.gcd(k, n_grids) == 1:
            out.append(k)
        k += 2
    return out


class RefTiles:
    """A layout of n_grids grids with displacement offsets, no hashing."""

    def __init__(self, n_grids, lo, hi, resolution, n_actions, wraps):
        self.g, self.lo, self.hi, self.n, self.k, self.wraps = n_grids, lo, hi, resolution, n_actions, wraps
        self.d = len(lo)
        delta = displacement(n_grids, self.d)
        self.m = [[(k * delta[j]) % n_grids for j in range(self.d)] for k in range(n_grids)]
        self.cells = [resolution[j] if wraps[j] else resolution[j] + 1 for j in range(self.d)]
        self.stride = [0] * self.d
        s = n_actions
        for j in reversed(range(self.d)):
            self.stride[j] = s
            s *= self.cells[j]
        self.per_grid = s

    def _position(self, j, x):
        n = float(self.n[j])
        t = (x - self.lo[j]) * (n / (self.hi[j] - self.lo[j]))
        if self.wraps[j]:
            if 0.0 <= t < n:
                return t
            r = t % n
            if r >= n:
                r -= n
            return r if 0.0 <= r < n else 0.0
        t = min(max(t, 0.0), n)
        return n if x >= self.hi[j] else t

    def encode(self, state, action):
        q_den = self.g
        out = []
        for k in range(self.g):
            f = k * self.per_grid + action
            for j in range(self.d):
                t = self._position(j, state[j])
                q = int(t)
                r = min(int((t - q) * q_den), q_den - 1)
                c = q + (1 if self.m[k][j] >= q_den - r else 0)
                if self.wraps[j] and c >= self.n[j]:
                    c -= self.n[j]
                f += c * self.stride[j]
            out.append(f)
        return out


def sum4(w, feats):
    lanes = [0.0, 0.0, 0.0, 0.0]
    for i, f in enumerate(feats):
        lanes[i % 4] += w[f]
    return (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])


class RefLearner:
    """The learners of model.md §4 in sweeps order, pattern by pattern."""

    def __init__(self, kind, n_features, n_grids, alpha=0.01, n_duplicates=10):
        self.kind, self.alpha, self.dup, self.m = kind, alpha, n_duplicates, n_grids
        self.w = [0.0] * n_features
        self.updated = [False] * n_features

    def value(self, feats):
        s = sum4(self.w, feats)
        return s if self.kind == "cmac" else s / self.m

    def fit(self, features, targets):
        w = self.w
        if self.kind == "aecmac-exact":
            sums, counts = {}, {}
            for feats, y in zip(features, targets):
                for f in feats:
                    sums[f] = sums.get(f, 0.0) + y
                    counts[f] = counts.get(f, 0) + 1
            for f in sums:
                w[f] = sums[f] / counts[f]
            return
        alpha = 1.0 / (self.dup * len(targets)) if self.kind == "aecmac" else self.alpha
        for _ in range(self.dup):
            for feats, y in zip(features, targets):
                if self.kind == "cmac":
                    step = alpha * (y - sum4(w, feats))
                    for f in feats:
                        w[f] += step
                else:
                    b = alpha * y
                    for f in feats:
                        if self.updated[f]:
                            w[f] = (1.0 - alpha) * w[f] + b
                        else:
                            w[f] = y
                            self.updated[f] = True
