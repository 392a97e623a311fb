#!/usr/bin/env python3
"""Bias and scatter of flocdem's per-aggregate fractal-dimension estimators on aggregates of
known D_f (files named df{D_f}_kf{k_f}_n{N}_s{seed}.csv, one aggregate each: FracVAL's from
tools/fracval_aggregates.py, planar ones from tools/tunable_cca_2d.py).

Runs `flocdem analyze` on each file and reads its columns: `fractal_dimension` (the join
hierarchy, else the even cuts), `fractal_dimension_even_cuts`, `fractal_dimension_correlation_integral`, `fractal_dimension_mass_radius`,
`fractal_dimension_gyration` (k_f = 1.3 stated). Adds the pair-correlation fit with a cutoff
function after Sorensen (`pair_cutoff_dimension` below, numpy/scipy, not in flocdem). Prints one
row per estimator and N: mean of (estimate - prescribed), sd between aggregates, max |error|,
count; the same for the relative error of `fractal_prefactor`; for DLCA files
(tools/fractal_dlca.py, no prescribed D_f) mean and sd of each estimate and how often the column
fell back to the even cuts. `--plot FILE.png` draws the errors against N (needs matplotlib).

    python3 tools/fractal_dimension_bench.py --flocdem target/release/flocdem DIR [DIR...]
"""

import argparse
import csv
import glob
import io
import math
import os
import re
import subprocess
import sys

import numpy as np

COLUMNS = {
    "join hierarchy (fractal_dimension)": "fractal_dimension",
    "even cuts": "fractal_dimension_even_cuts",
    "correlation integral": "fractal_dimension_correlation_integral",
    "mass-radius about the centre": "fractal_dimension_mass_radius",
    "N-R_g, k_f = 1.3 stated": "fractal_dimension_gyration",
}
SORENSEN = "pair correlation + cutoff (Sorensen)"


def pair_cutoff_dimension(p, a, bins=24, inner=2.0):
    """Pair-distance counts in log bins from `inner` a to the largest distance, fitted by Poisson
    maximum likelihood to the pair density of c(r) ~ r^(D_f - d) h(r/R_g) with the stretched
    exponential cutoff h(x) = exp(-(x/xi)^beta) (Sorensen and Roberts, J. Colloid Interface Sci.
    186 (1997) 447; Sorensen, Aerosol Sci. Technol. 35 (2001) 648): pairs at r are distributed as
    r^(D_f - 1) h(r/R_g). xi follows from D_f and beta through the second moment, sum over pairs
    r_ij^2 = N^2 R_g^2 (R_g of the centres), so D_f and beta are fitted."""
    from scipy.optimize import minimize
    from scipy.special import gammainc, gammaln

    n = len(p)
    c = p.mean(0)
    rg = math.sqrt(((p - c) ** 2).sum(1).mean())
    diff = p[:, None, :] - p[None, :, :]
    r = np.sqrt((diff ** 2).sum(-1))[np.triu_indices(n, 1)]
    edges = np.exp(np.linspace(math.log(inner * a), math.log(r.max() * 1.0001), bins + 1))
    counts, _ = np.histogram(r, edges)
    x = edges / rg

    def nll(theta):
        d, beta = theta
        if not (0.3 < d < 3.5 and 0.3 < beta < 8):
            return 1e30
        # <x^2> = xi^2 Gamma((D+2)/beta) / Gamma(D/beta) = 2 N / (N - 1)
        xi = math.sqrt(2 * n / (n - 1) / math.exp(gammaln((d + 2) / beta) - gammaln(d / beta)))
        f = np.diff(gammainc(d / beta, (x / xi) ** beta))
        f = np.clip(f / f.sum(), 1e-300, None)
        return -(counts * np.log(f)).sum()

    fits = [minimize(nll, [d0, b0], method="Nelder-Mead") for d0 in (1.5, 2.0, 2.5) for b0 in (1.5, 2.5)]
    return min(fits, key=lambda f: f.fun).x[0]


def analyze(flocdem, path):
    out = subprocess.run([flocdem, "analyze", path, "--probe-radius", "0"], capture_output=True,
                         text=True, check=True).stdout
    rows = list(csv.DictReader(io.StringIO(out)))
    if len(rows) != 1:
        raise SystemExit(f"{path}: expected one aggregate, found {len(rows)}")
    return rows[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--flocdem", default="target/release/flocdem")
    ap.add_argument("--plot")
    ap.add_argument("--no-sorensen", action="store_true")
    ap.add_argument("dirs", nargs="+")
    args = ap.parse_args()
    errors = {}  # (estimator, dim, N) -> list of errors
    per_file = []
    dlca = {}  # (estimator, dim, N) -> estimates on DLCA aggregates (no prescribed D_f)
    seen_names = set()
    for d in args.dirs:
        for path in sorted(glob.glob(os.path.join(d, "dlca*d_n*_s*.csv"))):
            m = re.search(r"dlca(\d)d_n(\d+)_s(\d+)", path)
            dim, n = int(m[1]), int(m[2])
            row = analyze(args.flocdem, path)
            for name, col in COLUMNS.items():
                if row[col]:
                    dlca.setdefault((name, dim, n), []).append(float(row[col]))
            fell_back = row["fractal_dimension"] == row["fractal_dimension_even_cuts"]
            dlca.setdefault(("fell back to even cuts", dim, n), []).append(float(fell_back))
        for path in sorted(glob.glob(os.path.join(d, "df*_kf*_n*_s*.csv"))):
            if os.path.basename(path) in seen_names:  # the same aggregate in two folders
                continue
            seen_names.add(os.path.basename(path))
            m = re.search(r"df([\d.]+)_kf([\d.]+)_n(\d+)_s(\d+)", path)
            df, n = float(m[1]), int(m[3])
            row = analyze(args.flocdem, path)
            data = np.genfromtxt(path, delimiter=",", names=True)
            dim = 3 if "z" in data.dtype.names else 2
            est = {name: float(row[col]) if row[col] else float("nan") for name, col in COLUMNS.items()}
            if not args.no_sorensen:
                p = np.stack([data[k] for k in ("x", "y", "z")[:dim]], 1)
                est[SORENSEN] = pair_cutoff_dimension(p, float(data["r"].mean()))
            for name, v in est.items():
                errors.setdefault((name, dim, n), []).append(v - df)
            kf = float(m[2])
            if row["fractal_prefactor"]:
                errors.setdefault(("k_f / prescribed - 1 (fractal_prefactor)", dim, n), []).append(
                    float(row["fractal_prefactor"]) / kf - 1)
            per_file.append((os.path.basename(path), dim, n, df, est))
            print(os.path.basename(path), " ".join(f"{v - df:+.4f}" for v in est.values()),
                  file=sys.stderr, flush=True)
    if errors:
        print("| estimator | dim | N | aggregates | bias (mean error) | sd | max abs error |")
        print("|---|---|---|---|---|---|---|")
    names_seen = list(dict.fromkeys(k[0] for k in errors))  # estimators in first-seen order
    for (name, dim, n), e in sorted(errors.items(), key=lambda kv: (-kv[0][1], names_seen.index(kv[0][0]), kv[0][2])):
        e = np.array(e)
        e = e[np.isfinite(e)]
        if len(e) == 0:
            print(f"| {name} | {dim}D | {n} | 0 | | | |")
            continue
        sd = e.std(ddof=1) if len(e) > 1 else float("nan")
        print(f"| {name} | {dim}D | {n} | {len(e)} | {e.mean():+.3f} | {sd:.3f} | {np.abs(e).max():.3f} |")
    if dlca:
        print()
        print("| DLCA (tools/fractal_dlca.py) | dim | N | aggregates | mean | sd |")
        print("|---|---|---|---|---|---|")
        seen = list(dict.fromkeys(k[0] for k in dlca))
        for (name, dim, n), v in sorted(dlca.items(), key=lambda kv: (-kv[0][1], seen.index(kv[0][0]), kv[0][2])):
            v = np.array(v)
            print(f"| {name} | {dim}D | {n} | {len(v)} | {v.mean():.3f} | {v.std(ddof=1):.3f} |")
    if args.plot and per_file:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = list(per_file[0][4].keys())
        fig, axes = plt.subplots(1, len(names), figsize=(2.9 * len(names), 3.4))
        for ax, name in zip(axes, names):
            for dim, marker in ((3, "o"), (2, "s")):
                pts = [(n * (1 + 0.03 * (df - 2)), est[name] - df) for _, d, n, df, est in per_file if d == dim]
                if pts:
                    ax.scatter(*zip(*pts), s=12, marker=marker, label=f"{dim}D", zorder=3)
            ax.axhspan(-0.05, 0.05, color="0.9", zorder=0)
            ax.axhline(0, color="k", lw=0.5)
            ax.set_xscale("log")
            ax.set_title(name, fontsize=8)
            ax.set_xlabel("N")
        axes[0].set_ylabel("estimate - prescribed D_f")
        axes[0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)


if __name__ == "__main__":
    main()
