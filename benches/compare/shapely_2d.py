"""Time shapely's union of buffered disks on the same 2D aggregate as benches/surface.rs.

Usage: python3 benches/compare/shapely_2d.py target/bench/surface2d_n500.csv [probe_radius=1] [rel_accuracy=1e-4]

Each expanded disk (radius r + rp) becomes a polygon with 4*quad_segs vertices; an inscribed
N-gon's perimeter is short by about pi^2/(6 N^2), so quad_segs is chosen for that to be below
rel_accuracy. Times buffer + union_all + boundary length (median of runs), and prints the
external boundary length and the number of holes (closed pores) to compare with flocdem's
"expanded union external boundary" line.
"""
import csv
import math
import statistics
import sys
import time

import shapely
from shapely.geometry import Point

path = sys.argv[1]
rp = float(sys.argv[2]) if len(sys.argv) > 2 else 1.0
acc = float(sys.argv[3]) if len(sys.argv) > 3 else 1e-4
rows = list(csv.DictReader(open(path)))
pts = [(float(r["x"]), float(r["y"]), float(r["r"])) for r in rows]
n_vertices = math.ceil(math.pi / math.sqrt(6 * acc))
quad_segs = max(1, math.ceil(n_vertices / 4))


def run():
    disks = [Point(x, y).buffer(r + rp, quad_segs=quad_segs) for x, y, r in pts]
    union = shapely.union_all(disks)
    polys = list(union.geoms) if union.geom_type == "MultiPolygon" else [union]
    external = sum(p.exterior.length for p in polys)
    holes = sum(len(p.interiors) for p in polys)
    return external, holes


times = []
runs = 7 if len(pts) > 1000 else 21
for _ in range(runs):
    t = time.perf_counter()
    external, holes = run()
    times.append(time.perf_counter() - t)
t = statistics.median(times)
print(f"shapely {shapely.__version__} n={len(pts)} rp={rp} quad_segs={quad_segs} ({4 * quad_segs} vertices/circle):"
      f" median {1e3 * t:.3f} ms, {1e6 * t / len(pts):.2f} us/particle, external boundary {external:.9f}, holes {holes}")
