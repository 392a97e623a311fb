"""Capture rates of the encounter model against the two-body rate k_fast / W, over many seeds.

Runs the slow-coagulation scene of src/validation/encounters.rs (1000 cells, a = 0.5 um, 0.5 %
volume, 3D periodic, 4 s at the default step, default interactions) with `flocdem run`, two runs
at a time, one thread each, and prints the mean and standard error over the seeds of the
expected captures (summary.json encounters.counts.expected_captures) over
(1/2) N (N - 1) / V x k_fast / W x t, W the Fuchs stability ratio the run reports for its pair.

    python3 tools/encounter_rates.py FLOCDEM ZETA_V IONIC_STRENGTH_M FIRST_SEED LAST_SEED [OUT_DIR]

e.g. `python3 tools/encounter_rates.py target/release/flocdem -0.025 0.1 1 12` (100 mM, W 7.4e2,
about 2 minutes per six seeds on two cores). Standard library only.
"""
import json
import math
import os
import re
import statistics
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

N, FRACTION, RADIUS = 1000, 0.005, 0.5e-6
BOLTZMANN = 1.380649e-23


def scene(zeta, ionic, seed):
    return f"""
name = "encounters"
[[species]]
name = "cells"
count = {N}
volume_fraction = {FRACTION}
radius = {RADIUS:e}
density = 1080.0
[chemistry]
ionic_strength_mol_per_l = {ionic}
[chemistry.species.cells]
zeta = {zeta}
[interactions]
[domain]
boundary = "periodic"
[gravity]
enabled = false
[run]
duration = 4.0
seed = {seed}
output_interval = 4.0
"""


def ratio(flocdem, out, zeta, ionic, seed):
    base = os.path.join(out, f"seed{seed}")
    with open(base + ".toml", "w") as f:
        f.write(scene(zeta, ionic, seed))
    subprocess.run([flocdem, "--threads", "1", "run", base + ".toml", "--out", base, "-q"], check=True, capture_output=True)
    with open(os.path.join(base, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(base, "scene.resolved.toml")) as f:
        resolved = f.read()
    temperature = float(re.search(r"temperature\s*=\s*([0-9.eE+-]+)", resolved).group(1))
    viscosity = float(re.search(r"viscosity\s*=\s*([0-9.eE+-]+)", resolved).group(1))
    w = summary["encounters"]["pairs"][0]["stability_ratio"]
    volume = N * 4 / 3 * math.pi * RADIUS**3 / FRACTION
    k_fast = 8 * BOLTZMANN * temperature / (3 * viscosity)
    expected = 0.5 * N * (N - 1) / volume * k_fast / w * summary["t_end_s"]
    return summary["encounters"]["counts"]["expected_captures"] / expected, w


def main():
    flocdem, zeta, ionic = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    seeds = range(int(sys.argv[4]), int(sys.argv[5]) + 1)
    out = sys.argv[6] if len(sys.argv) > 6 else f"out/encounter_rates_{zeta}_{ionic}"
    os.makedirs(out, exist_ok=True)
    with ThreadPoolExecutor(2) as pool:
        runs = list(pool.map(lambda s: ratio(flocdem, out, zeta, ionic, s), seeds))
    ratios = [r for r, _ in runs]
    mean = statistics.mean(ratios)
    error = statistics.stdev(ratios) / math.sqrt(len(ratios)) if len(ratios) > 1 else float("nan")
    print(f"zeta {zeta} V, {ionic} M: W {runs[0][1]:.4g}, {len(ratios)} runs: {mean:.3f} +- {error:.3f} of the two-body rate")
    print("per seed: " + ", ".join(f"{r:.3f}" for r in ratios))


if __name__ == "__main__":
    main()
