#!/usr/bin/env python3
"""FracVAL aggregates (pyfracval) as particle CSV files for flocdem's fractal-dimension tests.

FracVAL (Moran et al., Comput. Phys. Commun. 239 (2019) 225) makes tunable cluster-cluster
aggregates with N = k_f (R_g/a)^D_f at every join; pyfracval (PyPI) is its Python port. Here
R_g is pyfracval's own: mass-weighted, each sphere counting its own gyration 3/5 a^2 (a PCA
monomer has R_g = sqrt(3/5) a), i.e. flocdem's `radius_of_gyration_with_primaries`.

Monodisperse primaries (rp_gstd = 1), radius 1, default overlap tolerance 1e-6. One file per
aggregate, `df{D_f}_kf{k_f}_n{N}_s{seed}.csv` with columns x,y,z,r. The grid below is the
committed test data (tests/data/fracval/); `--grid bench` makes the larger set of
docs/fractal_dimension.md. Needs `pip install pyfracval==0.1.0`.

    python3 tools/fracval_aggregates.py --grid test -o tests/data/fracval
"""

import argparse
import itertools
import math
import os
import sys
import tempfile

import numpy as np

GRIDS = {
    # (D_f, k_f) pairs spanning D_f 1.4-2.6 and k_f 1.0-1.6 where FracVAL succeeds (low D_f
    # with a low k_f and high D_f with a high k_f make its PCA step fail), N, seeds.
    "test": dict(cases=[(1.4, 1.6), (1.8, 1.0), (1.8, 1.6), (2.1, 1.3), (2.5, 1.0), (2.6, 1.3)],
                 sizes=[100, 300, 1000], seeds=[1]),
    "bench": dict(cases=[(1.4, 1.6), (1.6, 1.3), (1.8, 1.0), (1.8, 1.6), (2.1, 1.0), (2.1, 1.3),
                         (2.3, 1.3), (2.5, 1.0)],
                  sizes=[100, 300, 1000], seeds=[11, 12]),
    # Held-out set (seeds never used while choosing the estimator): docs/fractal_dimension.md.
    "heldout": dict(cases=[(1.4, 1.6), (1.6, 1.3), (1.8, 1.0), (1.8, 1.6), (2.1, 1.0), (2.1, 1.3),
                           (2.3, 1.3), (2.5, 1.0)],
                    sizes=[100, 300, 1000], seeds=[21]),
}
# A seed whose run fails is replaced by seed + 1000, up to this many times; the file name
# holds the seed that made it.
RETRIES = 4


def generate(df, kf, n, seed):
    from pyfracval.main_runner import run_simulation

    config = dict(N=n, Df=df, kf=kf, rp_g=1.0, rp_gstd=1.0, tol_ov=1e-6,
                  n_subcl_percentage=0.1, ext_case=0)
    with tempfile.TemporaryDirectory() as scratch:
        ok, coords, radii = run_simulation(1, config, output_base_dir=scratch, seed=seed)
    if not ok:
        raise RuntimeError(f"pyfracval failed: D_f {df}, k_f {kf}, N {n}, seed {seed}")
    return coords, radii


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", choices=sorted(GRIDS), required=True)
    ap.add_argument("-o", "--output", required=True, help="folder for the CSV files")
    ap.add_argument("--sizes", help="comma-separated N, replacing the grid's")
    ap.add_argument("--seeds", help="comma-separated first seeds, replacing the grid's")
    ap.add_argument("--cases", help="comma-separated D_f:k_f pairs, replacing the grid's")
    args = ap.parse_args()
    os.makedirs(args.output, exist_ok=True)
    grid = dict(GRIDS[args.grid])
    if args.sizes:
        grid["sizes"] = [int(v) for v in args.sizes.split(",")]
    if args.seeds:
        grid["seeds"] = [int(v) for v in args.seeds.split(",")]
    if args.cases:
        grid["cases"] = [tuple(float(x) for x in c.split(":")) for c in args.cases.split(",")]
    for n, first_seed, (df, kf) in itertools.product(grid["sizes"], grid["seeds"], grid["cases"]):
        for seed in range(first_seed, first_seed + 1000 * RETRIES, 1000):
            path = os.path.join(args.output, f"df{df}_kf{kf}_n{n}_s{seed}.csv")
            if os.path.exists(path):
                break
            try:
                coords, radii = generate(df, kf, n, seed)
                break
            except RuntimeError as e:
                print(e, file=sys.stderr)
        else:
            continue
        if os.path.exists(path):
            continue
        c = coords.mean(axis=0)
        rg = math.sqrt(((coords - c) ** 2).sum(axis=1).mean() + 0.6)
        law = (n / kf) ** (1.0 / df)
        with open(path, "w") as f:
            f.write("x,y,z,r\n")
            for (x, y, z), r in zip(coords - c, radii):
                f.write(f"{x:.10g},{y:.10g},{z:.10g},{r:.10g}\n")
        print(f"{path}: R_g (with primaries) / law {rg / law:.6f}", file=sys.stderr, flush=True)


if __name__ == "__main__":
    main()
