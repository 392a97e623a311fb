#!/usr/bin/env python3
"""Planar tunable cluster-cluster aggregates of touching equal discs, N = k_f (R_g/a)^D_f.

An independent generator for the planar fractal-dimension tests: plain numpy, no flocdem code.
The algorithm is FracVAL's (Moran et al., Comput. Phys. Commun. 239 (2019) 225) reduced to the
plane: an aggregate of N discs is two sub-aggregates of N1 = N // 2 and N2 = N - N1 built the same
way, joined with their centres of mass a distance Gamma apart (Filippov, Zurita and Rosner,
J. Colloid Interface Sci. 229 (2000) 261, eq. for cluster-cluster aggregation):

    Gamma^2 = N^2 R_g^2 / (N1 N2) - N R_g1^2 / N2 - N R_g2^2 / N1,  R_g = a (N / k_f)^(1/D_f),

with R_g1, R_g2 the sub-aggregates' actual radii of gyration, each disc counting its own
gyration a^2/2 (FracVAL's convention: flocdem's `radius_of_gyration_with_primaries`), so
every joined aggregate obeys the law exactly whatever its parts did. The second sub-aggregate is
turned about its centre so that one of its discs touches one of the first's, and the join is kept
only when no two discs overlap. Where Gamma cannot be met (the smallest joins, N < 4, where
touching fixes the geometry) the parts touch at the nearest reachable distance, as FracVAL's small
clusters do; the law then holds from the first join that can meet it upwards, and the output
states the final relative error of R_g (round-off).

Writes one CSV of x,y,r (a = 1) and prints the relative error of R_g against the law.

    python3 tools/tunable_cca_2d.py --df 1.44 --kf 1.2 --n 300 --seed 1 -o OUT.csv
    python3 tools/tunable_cca_2d.py --grid test -o tests/data/planar
"""

import argparse
import itertools
import math
import os
import sys

import numpy as np

A = 1.0  # disc radius
CONTACT = 2.0 * A


def gyration(p):
    # With each disc's own gyration a^2/2, as FracVAL counts a sphere's 3/5 a^2.
    c = p.mean(axis=0)
    return math.sqrt(((p - c) ** 2).sum(axis=1).mean() + 0.5 * A * A), c


def target_rg(n, df, kf):
    return A * (n / kf) ** (1.0 / df)


def join(p1, p2, df, kf, rng, tries=400):
    """Joins two aggregates (arrays of centres) into one of N1 + N2 discs, or None."""
    n1, n2 = len(p1), len(p2)
    n = n1 + n2
    rg1, c1 = gyration(p1)
    rg2, c2 = gyration(p2)
    q1 = p1 - c1
    q2 = p2 - c2
    d1 = np.linalg.norm(q1, axis=1)
    d2 = np.linalg.norm(q2, axis=1)
    g2 = n * n * target_rg(n, df, kf) ** 2 / (n1 * n2) - n * rg1 ** 2 / n2 - n * rg2 ** 2 / n1
    gamma_max = d1.max() + d2.max() + CONTACT
    gamma = math.sqrt(g2) if g2 > 0 else 0.0
    exact = CONTACT * 0.999 < gamma < gamma_max
    # Not reachable exactly: start just inside the reachable range on Gamma's side and move
    # inwards 2 % a try (a join at exactly the farthest distance needs an aligned direction).
    g = gamma if exact else min(max(gamma, CONTACT), 0.98 * gamma_max)
    step = 0.98 if gamma > gamma_max else 1.02
    for _ in range(tries):
        theta = rng.uniform(0.0, 2.0 * math.pi)
        centre = g * np.array([math.cos(theta), math.sin(theta)])
        # Disc i of the first part can touch disc j of the second when |p_i - centre| is within
        # d_j +- 2a: then circle (centre, d_j) meets circle (p_i, 2a).
        dist = np.linalg.norm(q1 - centre, axis=1)
        pairs = np.argwhere(np.abs(dist[:, None] - d2[None, :]) <= CONTACT + 1e-9)
        if not exact:
            g = min(max(g * step, CONTACT), gamma_max)
        if len(pairs) == 0:
            continue
        for i, j in pairs[rng.permutation(len(pairs))[:20]]:
            pi, rj, rho = q1[i], d2[j], dist[i]
            if rho < 1e-12:
                continue
            # Intersection of circle(centre, rj) and circle(pi, 2a).
            a_ = (rj ** 2 - CONTACT ** 2 + rho ** 2) / (2 * rho)
            h2 = rj ** 2 - a_ ** 2
            if h2 < -1e-9:
                continue
            h2 = max(h2, 0.0)
            u = (pi - centre) / rho
            v = np.array([-u[1], u[0]])
            point = centre + a_ * u + rng.choice([-1.0, 1.0]) * math.sqrt(h2) * v
            phi = math.atan2(*(point - centre)[::-1]) - math.atan2(q2[j, 1], q2[j, 0])
            rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
            placed = centre + q2 @ rot.T
            gaps = np.linalg.norm(q1[:, None, :] - placed[None, :, :], axis=2)
            if gaps.min() >= CONTACT * (1.0 - 1e-9) and abs(np.linalg.norm(placed[j] - pi) - CONTACT) < 1e-9:
                return np.vstack([q1, placed])
    return None


def build(n, df, kf, rng):
    if n == 1:
        return np.zeros((1, 2))
    n1 = n // 2
    for _ in range(50):
        p = join(build(n1, df, kf, rng), build(n - n1, df, kf, rng), df, kf, rng)
        if p is not None:
            return p
    raise RuntimeError(f"could not join {n1} + {n - n1} at D_f {df}, k_f {kf}")


# The committed planar test data (tests/data/planar/): (D_f, k_f) about 2D DLCA's 1.44, N, seeds.
TEST_GRID = dict(cases=[(1.3, 1.2), (1.44, 1.0), (1.44, 1.5), (1.6, 1.2)], sizes=[100, 300], seeds=[1, 2])


def write(path, n, df, kf, seed):
    rng = np.random.default_rng(seed)
    p = build(n, df, kf, rng)
    rg, c = gyration(p)
    err = rg / target_rg(n, df, kf) - 1.0
    with open(path, "w") as f:
        f.write("x,y,r\n")
        for x, y in p - c:
            f.write(f"{x:.10g},{y:.10g},{A}\n")
    print(f"{path}: N {n}, D_f {df}, k_f {kf}, seed {seed}, R_g relative error {err:.1e}",
          file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--df", type=float)
    ap.add_argument("--kf", type=float)
    ap.add_argument("--n", type=int)
    ap.add_argument("--seed", type=int)
    ap.add_argument("--grid", choices=["test"], help="the committed set, into folder -o")
    ap.add_argument("-o", "--output", required=True)
    args = ap.parse_args()
    if args.grid:
        os.makedirs(args.output, exist_ok=True)
        for n, seed, (df, kf) in itertools.product(TEST_GRID["sizes"], TEST_GRID["seeds"], TEST_GRID["cases"]):
            write(os.path.join(args.output, f"df{df}_kf{kf}_n{n}_s{seed}.csv"), n, df, kf, seed)
    elif None in (args.df, args.kf, args.n, args.seed):
        ap.error("--df, --kf, --n and --seed, or --grid")
    else:
        write(args.output, args.n, args.df, args.kf, args.seed)


if __name__ == "__main__":
    main()
