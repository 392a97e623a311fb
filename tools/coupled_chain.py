#!/usr/bin/env python3
"""Finely stepped elastic-plastic chains with all their bonds coupled: the reference for how fast a
bond restructures when its neighbours bend and roll too (docs/restructuring.md, "The branches'
mobility").

A straight planar chain of L equal spheres (free-draining Stokes drag: zeta = 6 pi mu a,
zeta_r = 8 pi mu a^3), joined by sticking contacts (no separation, no slip). Its coordinates are the
first sphere's centre and every sphere's rotation angle; with no slip a bond's line of centres turns
at the mean of its two spheres' rotations, which fixes every centre's velocity. The resistance R in
these coordinates gives the mobility of the bonds' relative rotations rho, M = T R^-1 T^T (held
constant: the small-bend limit). Each bond carries the elastic-plastic law of
src/forces/elastic_rolling.rs: energy k u^2 / 2 in its elastic angle u = rho - psi, and where |u|
passes theta_c the rest orientation psi takes the excess. The bonds' rho step together by
Euler-Maruyama, d rho = -k M u dt + sqrt(2 kT M dt) xi, at a step far below the bending relaxation.
In units kT = k = zeta_r = 1, the depth b = k theta_c^2 / (2 kT) gives theta_c = sqrt(2 b).

Printed per bond: its long-time diffusion D_eff = (MSD(lag2) - MSD(lag1)) / (2 (lag2 - lag1)) over
all origins and chains, divided by F(b) (the one-component factor of src/theory/plastic_rolling.rs,
recomputed here by quadrature), next to two mobilities in units of 1/zeta_r: M's diagonal (the bond
with its neighbours free) and the bond's mobility with the rest of the chain held rigid (what
flocdem's rolling step uses, computed here from the 3x3 resistance of the two sides and the contact
point's velocity). The standard error comes from the spread between 8 groups of chains.

  python3 tools/coupled_chain.py --length 4 --depth 1.46
"""
import argparse

import numpy as np

ZETA, ZETA_R, A = 6.0 * np.pi, 8.0 * np.pi, 1.0  # viscosity 1, radius 1


def chain_mobility(length):
    """The relative rotations' mobility matrix (units 1/zeta_r) of a straight free-jointed chain."""
    n = 2 + length
    resistance = np.zeros((n, n))
    for k in range(length):
        vx, vy, spin = np.zeros(n), np.zeros(n), np.zeros(n)
        vx[0], vy[1], spin[2 + k] = 1.0, 1.0, 1.0
        for m in range(k):  # each bond before sphere k turns at the mean of its spheres' rotations
            vy[2 + m] += A
            vy[2 + m + 1] += A
        resistance += ZETA * (np.outer(vx, vx) + np.outer(vy, vy)) + ZETA_R * np.outer(spin, spin)
    to_bonds = np.zeros((length - 1, n))
    for k in range(length - 1):
        to_bonds[k, 2 + k + 1], to_bonds[k, 2 + k] = 1.0, -1.0
    return to_bonds @ np.linalg.inv(resistance) @ to_bonds.T * ZETA_R


def held_mobility(length, k):
    """Bond k's mobility (units 1/zeta_r) with both sides rigid, joined at the contact point."""
    x = np.arange(length) * 2.0 * A - (2.0 * A * k + A)
    side = lambda s: (ZETA * s.sum(), ZETA * (s * s).sum() + ZETA_R * len(s))
    (sa, ja), (sb, jb) = side(x[: k + 1]), side(x[k + 1 :])
    inverse = np.linalg.inv(np.array([[ZETA * length, sa, sb], [sa, ja, 0.0], [sb, 0.0, jb]]))
    return (inverse[1, 1] + inverse[2, 2] - 2.0 * inverse[1, 2]) * ZETA_R


def plastic_factor(b):
    s = np.linspace(-1.0, 1.0, 20001)
    return np.exp(-2.0 * b) * np.trapezoid(np.exp(b * s * s), s) / np.trapezoid(np.exp(-b * s * s), s)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--length", type=int, default=4)
    p.add_argument("--depth", type=float, default=1.46, help="b = k theta_c^2 / (2 kT)")
    p.add_argument("--chains", type=int, default=4000)
    p.add_argument("--time", type=float, default=400.0, help="run length, units zeta_r / k")
    p.add_argument("--step", type=float, default=2e-3, help="Euler-Maruyama step, units zeta_r / k")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    m = chain_mobility(a.length)
    noise = np.linalg.cholesky(2.0 * a.step * m)
    theta_c = np.sqrt(2.0 * a.depth)
    rng = np.random.default_rng(a.seed)
    bonds = a.length - 1
    rho, psi = np.zeros((a.chains, bonds)), np.zeros((a.chains, bonds))
    every = int(round(1.0 / a.step))
    samples = []
    for s in range(int(round(a.time / a.step))):
        rho = rho - a.step * ((rho - psi) @ m.T) + rng.standard_normal((a.chains, bonds)) @ noise.T
        u = rho - psi
        psi = np.where(np.abs(u) > theta_c, rho - np.sign(u) * theta_c, psi)
        if s % every == 0:
            samples.append(rho.copy())
    series = np.array(samples)  # time, chain, bond
    lag1, lag2 = 20, 100
    groups = np.array_split(np.arange(a.chains), 8)
    rates = []
    for g in groups:
        msd = lambda lag: ((series[lag:, g] - series[:-lag, g]) ** 2).mean(axis=(0, 1))
        rates.append((msd(lag2) - msd(lag1)) / (2.0 * (lag2 - lag1)))
    rates = np.array(rates) / plastic_factor(a.depth)
    mean, error = rates.mean(axis=0), rates.std(axis=0, ddof=1) / np.sqrt(len(groups))
    print(f"chain of {a.length}, b = {a.depth}, F(b) = {plastic_factor(a.depth):.4f}; mobilities in units of 1/zeta_r")
    print("bond | D_eff / (kT F(b)) | neighbours free (M's diagonal) | rest held (flocdem) | pair (2)")
    for k in range(bonds):
        print(f"{k} | {mean[k]:.3f} +- {error[k]:.3f} | {m[k, k]:.3f} | {held_mobility(a.length, k):.3f} | 2")


if __name__ == "__main__":
    main()
