"""Calibration of the encounter model's capture probability per crossing (src/timestep/encounter.rs).

A 1D walk on x > 0 with Gaussian steps of variance 2 D dt, started uniform: a walker whose step
ends at x < 0 is absorbed with probability P, else reflected (x -> -x). The absorbed count after
T steps is fitted with the exact radiation-boundary result for a uniform start,
M(t) = (D/kappa) (erfcx(kappa sqrt(t/D)) - 1) + 2 sqrt(D t / pi),
to give the effective Robin rate kappa(P). Erban and Chapman's first order is
kappa sqrt(dt/D) = P / sqrt(pi); this prints the ratio to it, (1 + c P) with c ~ 0.8 for
P = 0.01-0.3 (run: python3 tools/robin_calibration.py; numpy and scipy from PyPI).
"""
import numpy as np
from scipy.special import erfcx
from scipy.optimize import brentq

rng = np.random.default_rng(1)
D, dt = 0.5, 1.0
sig = np.sqrt(2 * D * dt)
T = 400
X = 12 * np.sqrt(D * T) + 10


def absorbed(kappa, t):
    a = kappa * np.sqrt(t / D)
    return (D / kappa) * (erfcx(a) - 1) + 2 * np.sqrt(D * t / np.pi)


for P in [0.01, 0.03, 0.1, 0.3]:
    n = 400_000
    x = rng.uniform(0, X, n)
    alive = np.ones(n, bool)
    count = 0
    for _ in range(T):
        x[alive] += sig * rng.standard_normal(alive.sum())
        cross = alive & (x < 0)
        cap = cross & (rng.random(n) < P)
        count += cap.sum()
        alive &= ~cap
        ref = cross & ~cap
        x[ref] = -x[ref]
    m = count / (n / X)
    kappa = brentq(lambda k: absorbed(k, T) - m, 1e-8, 1e3)
    ratio = kappa * np.sqrt(dt / D) / (P / np.sqrt(np.pi))
    print(f"P = {P}: kappa sqrt(dt/D) / (P/sqrt(pi)) = {ratio:.4f}; c = {(ratio - 1) / P:.3f}")
