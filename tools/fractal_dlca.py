#!/usr/bin/env python3
"""Hierarchical diffusion-limited cluster-cluster aggregates (DLCA), off-lattice, 2D or 3D, as
particle CSV files: aggregates whose mass-radius relation holds only statistically, unlike
FracVAL's (tools/fracval_aggregates.py) or the planar tunable ones (tools/tunable_cca_2d.py),
which obey N = k_f (R_g/a)^D_f exactly at every join.

Hierarchical DLCA (Botet, Jullien and Kolb, J. Phys. A 17 (1984) L75; Jullien and Kolb, J. Phys.
A 17 (1984) L639): N = 2^L unit spheres (discs) are paired at random, each pair made to meet by
Brownian translation, then the pairs are paired, and so on. The literature's D_f is about 1.42-1.44
in 2D and 1.78-1.80 in 3D. A meeting: cluster A fixed at the origin, B given a uniformly random
orientation and placed at a uniformly random direction on a launch sphere of radius
R_A + R_B + 2a (R the largest centre distance from the centre of mass); B walks on spheres
(each step a random direction with the length of the current surface gap, exact first passage
for Brownian translation without rotation) until the gap is below 1e-7 a, then is moved along
the closest pair to touch exactly; a walker farther than 8 launch radii is relaunched.

Not the code under test (numpy/scipy only). Writes each final aggregate as
`dlca{dim}d_n{N}_s{seed}.csv` (columns x,y[,z],r, radius 1) and prints the ensemble fit
ln N = ln k_f + D_f ln(R_g/a) over every intermediate cluster of at least 16 particles of all
the runs (R_g with the primaries' own gyration, 3/5 a^2 or a^2/2 as flocdem's
`radius_of_gyration_with_primaries`): the statistical D_f the per-aggregate estimates are
compared with (docs/fractal_dimension.md).

    python3 tools/fractal_dlca.py --dim 2 --levels 8 --seeds 1-8 -o /tmp/dlca2d
"""

import argparse
import math
import os

import numpy as np
from scipy.spatial import cKDTree


def random_rotation(rng, dim):
    if dim == 2:
        t = rng.uniform(0, 2 * math.pi)
        return np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


def unit(rng, dim):
    v = rng.normal(size=dim)
    return v / np.linalg.norm(v)


def meet(a, b, rng, dim, eps=1e-7):
    """B (centred) brought by Brownian translation to touch A (centred); returns B's positions."""
    b = b @ random_rotation(rng, dim).T
    ra = np.linalg.norm(a, axis=1).max()
    rb = np.linalg.norm(b, axis=1).max()
    launch = ra + rb + 2.0
    tree = cKDTree(a)
    while True:
        x = launch * unit(rng, dim)
        while True:
            d, i = tree.query(b + x)
            k = int(np.argmin(d))
            gap = d[k] - 2.0
            if gap < eps:
                pa, pb = a[i[k]], b[k] + x
                x = x + (pa - pb) / d[k] * (d[k] - 2.0)
                return b + x
            x = x + gap * unit(rng, dim)
            if np.linalg.norm(x) > 8 * launch:
                break


def gyration(p, dim):
    own = 0.6 if dim == 3 else 0.5
    c = p.mean(0)
    return math.sqrt(((p - c) ** 2).sum(1).mean() + own)


def run(dim, levels, seed):
    rng = np.random.default_rng(seed)
    clusters = [np.zeros((1, dim)) for _ in range(2 ** levels)]
    history = []
    while len(clusters) > 1:
        order = rng.permutation(len(clusters))
        merged = []
        for j in range(0, len(order), 2):
            a = clusters[order[j]] - clusters[order[j]].mean(0)
            b = clusters[order[j + 1]] - clusters[order[j + 1]].mean(0)
            c = np.vstack([a, meet(a, b, rng, dim)])
            c -= c.mean(0)
            merged.append(c)
            history.append((len(c), gyration(c, dim)))
        clusters = merged
    return clusters[0], history


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dim", type=int, choices=(2, 3), required=True)
    ap.add_argument("--levels", type=int, required=True, help="N = 2^levels")
    ap.add_argument("--seeds", required=True, help="first-last, e.g. 1-8")
    ap.add_argument("-o", "--output", required=True)
    args = ap.parse_args()
    os.makedirs(args.output, exist_ok=True)
    first, last = (int(v) for v in args.seeds.split("-"))
    history = []
    for seed in range(first, last + 1):
        p, h = run(args.dim, args.levels, seed)
        history += h
        n = len(p)
        path = os.path.join(args.output, f"dlca{args.dim}d_n{n}_s{seed}.csv")
        cols = ("x", "y", "z")[: args.dim]
        with open(path, "w") as f:
            f.write(",".join(cols) + ",r\n")
            for q in p:
                f.write(",".join(f"{v:.10g}" for v in q) + ",1\n")
        print(f"{path}: R_g (with primaries) {gyration(p, args.dim):.4f}", flush=True)
    pts = np.array([(math.log(g), math.log(n)) for n, g in history if n >= 16])
    slope, intercept = np.polyfit(pts[:, 0], pts[:, 1], 1)
    print(f"ensemble fit over {len(pts)} clusters of 16-{2 ** args.levels}: D_f {slope:.4f}, "
          f"k_f {math.exp(intercept):.4f}")
    # The same relation level by level: every cluster of one level has the same N, so the slope
    # between the mean ln R_g of consecutive levels is the local D_f at that size, free of the
    # unweighted fit's pull towards the many small clusters; the fit over the levels from 64 up
    # weights each size once.
    by_size = {}
    for n, g in history:
        by_size.setdefault(n, []).append(math.log(g))
    sizes = sorted(by_size)
    mean_log_rg = {n: sum(v) / len(v) for n, v in by_size.items()}
    print("N, clusters, mean R_g/a, local D_f (from N/2)")
    for k, n in enumerate(sizes):
        local = ""
        if k > 0:
            local = f"{math.log(n / sizes[k - 1]) / (mean_log_rg[n] - mean_log_rg[sizes[k - 1]]):.4f}"
        print(f"{n}, {len(by_size[n])}, {math.exp(mean_log_rg[n]):.4f}, {local}")
    levels = np.array([(mean_log_rg[n], math.log(n)) for n in sizes if n >= 64])
    if len(levels) >= 2:
        slope, intercept = np.polyfit(levels[:, 0], levels[:, 1], 1)
        print(f"fit over the level means of 64-{sizes[-1]}: D_f {slope:.4f}, k_f {math.exp(intercept):.4f}")

if __name__ == "__main__":
    main()
