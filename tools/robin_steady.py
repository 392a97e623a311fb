"""Calibration of the encounter model's capture probability per crossing P against the Robin rate kappa
(src/timestep/encounter.rs, "Per-step probability"), in the steady state.

A 1D walk with Gaussian steps of variance 2 D dt: a walker whose step ends below x = 0 is absorbed
with probability P, else reflected (x -> -x), as the model's edge does; walkers are injected at a
steady rate K per step near x = L and reflected at x = L2 > L. In the steady state the density
between 0 and L is linear, c(x) = c0 + (J / D) x with J = K the absorbed flux, and the Robin rate the
boundary acts with is kappa = J / c0, c0 the line's intercept (the far field's, fitted away from the
boundary layer of a step's width; the slope checks J / D). Started from the expected profile and run
past its relaxation (L^2 / D = 1800 steps), so that J is K. Prints kappa sqrt(dt/D) / (P / sqrt(pi)),
Erban and Chapman's first order being 1, and c in 1 + c P.

Run: python3 tools/robin_steady.py SEED P1,P2,... (numpy from PyPI; about a minute per P).
"""
import sys

import numpy as np

rng = np.random.default_rng(int(sys.argv[1]) if len(sys.argv) > 1 else 1)
D, dt = 0.5, 1.0
sig = np.sqrt(2 * D * dt)
L, L2 = 30.0, 34.0
probabilities = [float(p) for p in sys.argv[2].split(",")] if len(sys.argv) > 2 else [0.03, 0.1, 0.2, 0.3, 0.38, 0.5]
for P in probabilities:
    K = 100
    kappa_guess = P / np.sqrt(np.pi) * (1 + 0.7 * P) * np.sqrt(D / dt)
    c0, slope = K / kappa_guess, K / D
    # The expected steady profile: linear to L, flat beyond.
    mass_ramp, mass_flat = (c0 + 0.5 * slope * L) * L, (c0 + slope * L) * (L2 - L)
    n = rng.poisson(mass_ramp + mass_flat)
    u = rng.random(n)
    flat = u > mass_ramp / (mass_ramp + mass_flat)
    # Inverse of the ramp's cumulative c0 x + slope x^2 / 2.
    target = rng.random(n) * mass_ramp
    x = np.where(flat, L + rng.random(n) * (L2 - L), (-c0 + np.sqrt(c0 * c0 + 2 * slope * target)) / slope)
    absorbed, samples = 0, 0
    edges = np.linspace(0, L, 61)
    hist = np.zeros(len(edges) - 1)
    burn, run = 2000, 8000
    for step in range(burn + run):
        x = np.concatenate([x, rng.uniform(L - 0.5, L + 0.5, K)])
        x += sig * rng.standard_normal(x.size)
        x = np.where(x > L2, 2 * L2 - x, x)
        cap = (x < 0) & (rng.random(x.size) < P)
        if step >= burn:
            absorbed += cap.sum()
        x = x[~cap]
        x = np.abs(x)
        if step >= burn and step % 5 == 0:
            hist += np.histogram(x, edges)[0]
            samples += 1
    J = absorbed / run / dt
    c = hist / samples / (edges[1] - edges[0])
    mid = 0.5 * (edges[1:] + edges[:-1])
    keep = (mid > 5) & (mid < 25)
    s, intercept = np.polyfit(mid[keep], c[keep], 1)
    ratio = (J / intercept) * np.sqrt(dt / D) / (P / np.sqrt(np.pi))
    print(f"P = {P}: J {J:.2f} of {K}, slope {s:.2f} (J/D {J / D:.2f}), c0 {intercept:.1f}: kappa sqrt(dt/D) / (P/sqrt(pi)) = {ratio:.4f}; c = {(ratio - 1) / P:.3f}", flush=True)
