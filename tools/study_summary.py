#!/usr/bin/env python3
"""Markdown tables of a combined sweep (docs/reference_study.md "The study at scale").

    python3 tools/study_summary.py out/study_at_scale
    python3 tools/study_summary.py --union UNION_DIR out/study_at_scale out/study_at_scale_free

The second form pools the final aggregates of several sweeps (a `sweep` column names each
one's folder; grid columns one sweep lacks are left empty) into UNION_DIR/final_aggregates.csv,
for `flocdem fit UNION_DIR/final_aggregates.csv -o UNION_DIR/fit.json --plot UNION_DIR/plots`;
run on UNION_DIR afterwards (it has no sweep.csv or trend.json), the script prints the spread,
the binned means of S against C and D_f (six equal-count bins, mean +- 1.96 sd / sqrt n,
computed here), the rank correlations and the fit.

Reads what `flocdem sweep` wrote into the folder: sweep.csv (one row per point), each point's
summary.json (wall time), final_aggregates.csv, trend.json and fit.json. Prints the points, the
spread of the final aggregates of 30+ particles, the binned means of S = external / primary
surface against C and D_f with their 95 % intervals (trend.json), Spearman's rho of S with C,
with each D_f estimator and with the size, the fitted forms with 95 %
intervals (estimate +- 1.96 standard errors) and the hinge scans (fit.json threshold_scans).
Standard library only.
"""
import csv
import json
import math
import statistics
import sys
from pathlib import Path

MIN_FRACTAL = 30  # particles: the per-aggregate D_f is defined from here (fractal.rs)


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return None


def percentile(values, q):
    v = sorted(values)
    k = (len(v) - 1) * q
    lo, hi = int(k), min(int(k) + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (k - lo)


def points_table(out):
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    fixed = {"point", "folder", "status", "n_particles", "t_end_s", "stability_ratio", "n_aggregates_initial",
             "n_aggregates", "aggregation_factor", "mean_aggregate_size", "largest_aggregate_size",
             "mean_coordination_number", "fractal_dimension", "fractal_dimension_se", "total_surface_fraction",
             "external_surface_fraction", "closed_pore_surface_fraction", "n_closed_pores", "fit"}
    swept = [k for k in rows[0] if k not in fixed]
    print("| " + " | ".join(swept) + " | aggregates | largest | mean C | ensemble D_f | external / primary | wall (s) |")
    print("|" + "---|" * (len(swept) + 6))
    walls = []
    for r in rows:
        summary = json.load(open(out / r["folder"] / "summary.json"))
        wall = summary.get("wall_time_s") or 0.0
        walls.append(wall)
        d = number(r["fractal_dimension"])
        df = "-" if d is None else f"{d:.2f} +- {float(r['fractal_dimension_se']):.2f}"
        print("| " + " | ".join(r[k] for k in swept)
              + f" | {r['n_aggregates']} | {r['largest_aggregate_size']} | {float(r['mean_coordination_number']):.2f}"
              + f" | {df} | {float(r['external_surface_fraction']):.3f} | {wall:.0f} |")
    print(f"\n{len(rows)} points, {sum(walls):.0f} s of point wall time in all (longest {max(walls):.0f} s).\n")


def spread(out):
    rows = list(csv.DictReader(open(out / "final_aggregates.csv")))
    big = [r for r in rows if number(r["n_particles"]) is not None and float(r["n_particles"]) >= MIN_FRACTAL]
    with_d = [r for r in big if number(r["fractal_dimension"]) is not None]
    c = [float(r["coordination_number"]) for r in big]
    d = [float(r["fractal_dimension"]) for r in with_d]
    print(f"Final aggregates: {len(rows)}; of {MIN_FRACTAL}+ particles: {len(big)}, {len(with_d)} with a D_f.\n")
    print("| quantity | min | 10th pct | median | 90th pct | max |")
    print("|---|---|---|---|---|---|")
    for name, v in (("C (30+ particles)", c), ("D_f", d)):
        if v:
            print(f"| {name} | {min(v):.2f} | {percentile(v, 0.1):.2f} | {statistics.median(v):.2f} | "
                  f"{percentile(v, 0.9):.2f} | {max(v):.2f} |")
    print()


def ranks(v):
    order = sorted(range(len(v)), key=lambda i: v[i])
    r = [0.0] * len(v)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and v[order[j + 1]] == v[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2  # ties at their mean rank
        i = j + 1
    return r


def spearman(x, y):
    """Spearman's rho with the 95 % interval tanh(atanh(rho) +- 1.96 sqrt(1.06 / (n - 3)))."""
    rx, ry = ranks(x), ranks(y)
    n = len(x)
    mx, my = sum(rx) / n, sum(ry) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(rx, ry))
    rho = sxy / (sum((a - mx) ** 2 for a in rx) * sum((b - my) ** 2 for b in ry)) ** 0.5
    half = 1.96 * (1.06 / (n - 3)) ** 0.5
    z = math.atanh(max(min(rho, 0.999999), -0.999999))
    return rho, math.tanh(z - half), math.tanh(z + half)


def estimators(out):
    """S of the aggregates with a D_f against each structure column (the D_f estimators side by
    side: docs/fractal_dimension.md), and C against the reported D_f."""
    rows = [r for r in csv.DictReader(open(out / "final_aggregates.csv")) if number(r["fractal_dimension"]) is not None]
    s = [float(r["external_surface"]) / float(r["primary_surface"]) for r in rows]
    print(f"Rank correlations over the {len(rows)} final aggregates with a D_f:\n")
    print("| S against | n | Spearman rho (95 % CI) |")
    print("|---|---|---|")
    for column in ("coordination_number", "fractal_dimension", "fractal_dimension_gyration",
                   "fractal_dimension_correlation_integral", "fractal_dimension_mass_radius", "n_particles"):
        pairs = [(number(r[column]), v) for r, v in zip(rows, s) if number(r[column]) is not None]
        if len(pairs) >= 10:
            rho, lo, hi = spearman([p[0] for p in pairs], [p[1] for p in pairs])
            print(f"| {column} | {len(pairs)} | {rho:.2f} ({lo:.2f} to {hi:.2f}) |")
    rho, lo, hi = spearman([float(r["coordination_number"]) for r in rows], [float(r["fractal_dimension"]) for r in rows])
    print(f"\nC against the reported D_f: Spearman rho {rho:.2f} ({lo:.2f} to {hi:.2f}).\n")


def trend(out):
    t = json.load(open(out / "trend.json"))
    print(f"trend.json: {t['statement']}\n")
    for key, symbol in (("coordination_number", "C"), ("fractal_dimension", "D_f")):
        a = t[key]
        s = a.get("spearman")
        rho = "-" if s is None else f"{s['rho']:.2f} (95 % CI {s['ci_low']:.2f} to {s['ci_high']:.2f})"
        print(f"S against {symbol}: {a['n']} aggregates, verdict {a['verdict']}, Spearman rho {rho}\n")
        print(f"| {symbol} range | n | mean {symbol} | mean S | 95 % CI |")
        print("|---|---|---|---|---|")
        for b in a["bins"]:
            print(f"| {b['x_min']:.2f}-{b['x_max']:.2f} | {b['n']} | {b['x_mean']:.2f} | {b['s_mean']:.3f} | "
                  f"{b['s_ci_low']:.3f}-{b['s_ci_high']:.3f} |")
        print()


def fit(out):
    path = out / "fit.json"
    if not path.exists():
        print("fit.json: not written\n")
        return
    f = json.load(open(path))
    print(f"fit.json: {f['rows']['used']} aggregates, best form {f['best_model']}\n")
    print("| form | formula | AIC | R^2 (of S) | coefficients (95 % CI: +- 1.96 SE) |")
    print("|---|---|---|---|---|")
    for m in f["models"]:
        coeffs = "; ".join(f"{c['name']} {c['value']:.4g} +- {1.96 * c['standard_error']:.2g}" for c in m["coefficients"])
        print(f"| {m['form']} | {m['formula']} | {m['aic']:.1f} | {m['r_squared_of_s']:.2f} | {coeffs} |")
    print()
    scans = f.get("threshold_scans") or []
    if scans:
        print("| hinge in | X* | 95 % profile interval | scanned | AIC against the linear form |")
        print("|---|---|---|---|---|")
        for s in scans:
            lo, hi = s["threshold_interval_95"]
            a, b = s["scanned"]
            print(f"| {s['predictor']} | {s['threshold']:.2f} | {lo:.2f}-{hi:.2f} | {a:.2f}-{b:.2f} | "
                  f"{s['delta_aic_vs_linear']:+.1f} |")
        print()


def union(target, sweeps):
    """Pools the sweeps' final_aggregates.csv into target/final_aggregates.csv."""
    tables = [(Path(w), list(csv.DictReader(open(Path(w) / "final_aggregates.csv")))) for w in sweeps]
    columns = ["sweep"]
    for _, rows in tables:
        for c in rows[0].keys() if rows else []:
            if c not in columns:
                columns.append(c)
    target.mkdir(parents=True, exist_ok=True)
    with open(target / "final_aggregates.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns, restval="")
        writer.writeheader()
        for folder, rows in tables:
            for r in rows:
                writer.writerow({"sweep": folder.name, **r})
    print(f"{target / 'final_aggregates.csv'}: {sum(len(r) for _, r in tables)} aggregates from {len(tables)} sweeps")


def binned(out, bins=6):
    """Six equal-count bins of S against C (aggregates of 10+) and D_f (those with a D_f)."""
    rows = list(csv.DictReader(open(out / "final_aggregates.csv")))
    for column, symbol, keep in (("coordination_number", "C", lambda r: float(r["n_particles"]) >= 10),
                                 ("fractal_dimension", "D_f", lambda r: number(r["fractal_dimension"]) is not None)):
        pairs = sorted((float(r[column]), float(r["external_surface"]) / float(r["primary_surface"])) for r in rows if keep(r))
        rho, lo, hi = spearman([p[0] for p in pairs], [p[1] for p in pairs])
        print(f"S against {symbol}: {len(pairs)} aggregates, Spearman rho {rho:.2f} (95 % CI {lo:.2f} to {hi:.2f})\n")
        print(f"| {symbol} range | n | mean {symbol} | mean S | 95 % CI |")
        print("|---|---|---|---|---|")
        for k in range(bins):
            part = pairs[k * len(pairs) // bins:(k + 1) * len(pairs) // bins]
            x = [p[0] for p in part]
            y = [p[1] for p in part]
            half = 1.96 * statistics.stdev(y) / math.sqrt(len(y))
            m = statistics.mean(y)
            print(f"| {x[0]:.2f}-{x[-1]:.2f} | {len(part)} | {statistics.mean(x):.2f} | {m:.3f} | {m - half:.3f}-{m + half:.3f} |")
        print()


def main():
    if len(sys.argv) >= 4 and sys.argv[1] == "--union":
        union(Path(sys.argv[2]), sys.argv[3:])
        return
    if len(sys.argv) != 2:
        sys.exit("usage: study_summary.py SWEEP_OUT_FOLDER | --union UNION_DIR SWEEP_OUT_FOLDER...")
    out = Path(sys.argv[1])
    if (out / "sweep.csv").exists():
        points_table(out)
    spread(out)
    if (out / "trend.json").exists():
        trend(out)
    else:
        binned(out)
    estimators(out)
    fit(out)


if __name__ == "__main__":
    main()
