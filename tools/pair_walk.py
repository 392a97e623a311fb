#!/usr/bin/env python3
"""The relative walk of one pair over a wide barrier, apart from the engine (issue 14 item 1).

Reads a pair profile written by `flocdem dlvo SCENE -o profile.csv` (gap_m, force_N, energy_kT)
and walks the pair's relative coordinate in 3D as the engine's free step does (Euler-Maruyama:
the force at the step's start, Gaussian noise of variance 2 D dt per axis, D the relative
diffusivity 2 kT / (6 pi eta a)), from the gap 4 kT below the barrier's top on its outer flank
until it reaches 6 kT below the top on the inner side (a capture) or 0.5 kT on the outside (an
escape), as `validation::wide_barriers` samples the engine. Against the radial problem's
splitting probability (trapezoid rule over the profile, written here).

Schemes: `em` (the plain step); `substeps` (pairs within the window gap walk their step in M
substeps of a Brownian bridge with the same end, the force at each substep's start: what
`timestep::substeps` does). `--bridge-to GAP` makes GAP the capture and counts the crossings
of it between steps' ends (a Brownian bridge, probability exp(-2 d0 d1 / sigma^2)): where along
the barrier the step loses the rate.

    flocdem dlvo slow.toml -o profile.csv   # prints the step: dt 1.019e-4 s
    python3 tools/pair_walk.py profile.csv --dt 1.019e-4 --scheme em
    python3 tools/pair_walk.py profile.csv --dt 1.019e-4 --scheme substeps --substeps 33 --window-kt 1.5

numpy only; 4e5 pairs take about 10 s per scheme.
"""
import argparse

import numpy as np

BOLTZMANN = 1.380649e-23


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("profile")
    p.add_argument("--dt", type=float, required=True, help="the run's step (s)")
    p.add_argument("--radius", type=float, default=0.5e-6)
    p.add_argument("--temperature", type=float, default=298.15)
    p.add_argument("--viscosity", type=float, default=0.89e-3)
    p.add_argument("--scheme", choices=["em", "substeps"], default="em")
    p.add_argument("--substeps", type=int, default=64)
    p.add_argument("--window-kt", type=float, default=None, help="substep within the gap where U falls to this (kT); default 4 kT below the top")
    p.add_argument("--bridge-to", type=float, default=None, help="capture gap (m), crossings between steps counted")
    p.add_argument("--pairs", type=int, default=400_000)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()

    data = np.loadtxt(a.profile, delimiter=",", skiprows=1)
    gap, force, energy = data[:, 0], data[:, 1], data[:, 2]
    kt = BOLTZMANN * a.temperature
    f_kt = force / kt  # 1/m, positive pushes apart
    contact = 2.0 * a.radius
    d_rel = 2.0 * kt / (6.0 * np.pi * a.viscosity * a.radius)
    sigma = np.sqrt(2.0 * d_rel * a.dt)

    top_k = np.argmax(np.where(gap > 0.5e-9, energy, -np.inf))
    top, u_top = gap[top_k], energy[top_k]
    outside, inside = slice(top_k, None), slice(None, top_k + 1)

    def level_out(u):
        return np.interp(-u, -energy[outside], gap[outside])

    def level_in(u):
        return np.interp(u, energy[inside], gap[inside])

    start, escape = level_out(u_top - 4.0), level_out(0.5)
    capture = a.bridge_to if a.bridge_to is not None else level_in(u_top - 6.0)
    window = level_out(a.window_kt if a.window_kt is not None else u_top - 4.0)

    hh = np.linspace(capture, escape, 400_001)
    g = np.exp(np.interp(hh, gap, energy)) / (contact + hh) ** 2
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(hh))])
    reference = (cum[-1] - np.interp(start, hh, cum)) / cum[-1]

    def drift(x, h, scale):
        return (np.interp(h, gap, f_kt) * d_rel * a.dt * scale / np.linalg.norm(x, axis=1))[:, None] * x

    rng = np.random.default_rng(a.seed)
    n = a.pairs
    x = np.zeros((n, 3))
    x[:, 0] = contact + start
    alive = np.ones(n, bool)
    captured = 0
    while alive.any():
        idx = np.flatnonzero(alive)
        x0 = x[idx]
        h0 = np.linalg.norm(x0, axis=1) - contact
        noise = rng.standard_normal(x0.shape) * sigma
        x1 = x0 + drift(x0, np.maximum(h0, gap[0]), 1.0) + noise
        h1 = np.linalg.norm(x1, axis=1) - contact
        if a.scheme == "substeps":
            sel = np.minimum(h0, h1) < window
            if sel.any():
                m = a.substeps
                xs = x0[sel].copy()
                inc = rng.standard_normal((len(xs), m, 3)) * (sigma / np.sqrt(m))
                inc += (noise[sel][:, None, :] - inc.sum(axis=1, keepdims=True)) / m
                done = np.zeros(len(xs), bool)
                for k in range(m):
                    hk = np.linalg.norm(xs, axis=1) - contact
                    step = drift(xs, np.maximum(hk, gap[0]), 1.0 / m)
                    step[done] = 0.0
                    xs = xs + step + inc[:, k, :]
                    done |= np.linalg.norm(xs, axis=1) - contact <= capture
                x1[sel] = xs
                h1 = np.linalg.norm(x1, axis=1) - contact
        hit = h1 <= capture
        if a.bridge_to is not None:
            d0, d1 = np.maximum(h0 - capture, 0.0), np.maximum(h1 - capture, 0.0)
            hit |= rng.random(len(idx)) < np.exp(-2.0 * d0 * d1 / sigma**2)
        gone = hit | (h1 >= escape)
        captured += hit.sum()
        x[idx] = x1
        alive[idx[gone]] = False
    measured = captured / n
    error = np.sqrt((1.0 - measured) / (measured * n))
    print(f"barrier {u_top:.2f} kT at {1e9 * top:.1f} nm; rms step {1e9 * sigma:.1f} nm; start {1e9 * start:.1f} nm, capture {1e9 * capture:.1f} nm, escape {1e9 * escape:.1f} nm")
    print(f"{a.scheme}: P {measured:.5f}, radial problem {reference:.5f}: ratio {measured / reference:.3f} +- {error:.3f}")


if __name__ == "__main__":
    main()
