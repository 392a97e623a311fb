"""Time FreeSASA's Lee-Richards on the same 3D aggregate as benches/surface.rs, at the slice
count that reaches a given relative accuracy against flocdem's exact accessible area.

Usage: python3 benches/compare/freesasa_3d.py target/bench/surface3d_n500.csv EXACT [probe_radius=1] [rel_accuracy=1e-3]

EXACT: flocdem's "accessible area of the expanded spheres" line from `cargo bench --bench
surface` (FreeSASA's SASA is the area of the expanded spheres, not mapped back). The script
doubles n-slices from 2 until |SASA - EXACT| / EXACT <= rel_accuracy, then times that setting
(median of runs, one thread). FreeSASA does not separate cavities.
"""
import csv
import statistics
import sys
import time

import freesasa

path, exact = sys.argv[1], float(sys.argv[2])
rp = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0
acc = float(sys.argv[4]) if len(sys.argv) > 4 else 1e-3
rows = list(csv.DictReader(open(path)))
coords, radii = [], []
for r in rows:
    coords += [float(r["x"]), float(r["y"]), float(r["z"])]
    radii.append(float(r["r"]))


def sasa(slices):
    params = freesasa.Parameters({"algorithm": freesasa.LeeRichards, "probe-radius": rp, "n-slices": slices, "n-threads": 1})
    return freesasa.calcCoord(coords, radii, params).totalArea()


slices = 2
while True:
    err = abs(sasa(slices) - exact) / exact
    if err <= acc or slices > 100000:
        break
    slices *= 2
# Refine between slices/2 and slices by bisection for the smallest passing count.
lo, hi = slices // 2, slices
while hi - lo > 1:
    mid = (lo + hi) // 2
    if abs(sasa(mid) - exact) / exact <= acc:
        hi = mid
    else:
        lo = mid
slices = hi
times = []
for _ in range(11):
    t = time.perf_counter()
    area = sasa(slices)
    times.append(time.perf_counter() - t)
t = statistics.median(times)
print(f"FreeSASA Lee-Richards n={len(radii)} rp={rp} n-slices={slices}: SASA {area:.6f} vs exact {exact:.6f},"
      f" rel error {abs(area - exact) / exact:.2e}; median {1e3 * t:.3f} ms")
