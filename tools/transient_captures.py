"""Two-body captures from a uniform start: the radial Smoluchowski problem solved in time.

A suspension placed at random starts with its pairs spread uniformly, not in the steady profile
the two-body rate k_ss = k_fast / W describes. Until the pairs' profile has relaxed, captures come
faster than k_ss (Smoluchowski's transient: for a perfect sink k(t) = k_D (1 + R / sqrt(pi D t)),
and behind a barrier the excess is about 1/W of that). This solves the time-dependent radial
problem of one pair, written apart from the engine (numpy only):

    dc/dt = (1 / r^2) d/dr [ r^2 D e^{-U} d(c e^{U})/dr ],   c(r, 0) = 1 for r > a_i + a_j,

with U(r) the pair's energy from `flocdem dlvo -o PROFILE.csv` (gap_m, force_N, energy_kT; zero
beyond the table's end), D the relative diffusivity kT / (6 pi eta) (1/a_i + 1/a_j) without
hydrodynamic interactions (as the engine and the Fuchs quadrature), absorbing where the well is
`--sink-kt` deep, reflecting far away. Finite volumes whose fluxes are exact for the steady state
(Scharfetter-Gummel: each face's flux from the integral of e^U / r^2 across it), backward Euler in
log-spaced time steps (the result is checked against half as many steps and half as many nodes).

It prints, at each time asked, the captures per unit pair density over k_ss t (k_ss from the same
quadrature of the whole profile; W printed beside the profile's own). With `--edge-nm`, also the
share that the engine counts apart (`inside_expected_captures`: pairs placed inside the encounter
model's edge, decided once by their splitting probability), so that `approaches` is what its
`expected_captures` count from outside.

Run: python3 tools/transient_captures.py PROFILE.csv [--radius 0.5e-6] [--times 1,2,4]
     [--edge-nm 130.15]
"""
import argparse
import math

import numpy as np

BOLTZMANN = 1.380649e-23


def load_profile(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    return np.asarray(data["gap_m"], float), np.asarray(data["energy_kT"], float)


def energy(h, gaps, u):
    """U(h) in kT: the table interpolated linearly in log gap, zero beyond its end."""
    out = np.interp(np.log(h), np.log(gaps), u)
    return np.where(h > gaps[-1], 0.0, out)


def face_integrals(r, contact, gaps, u, sub=64):
    """G_i = integral of e^U / r^2 over [r_i, r_{i+1}] (Simpson, `sub` panels per face)."""
    g = np.empty(len(r) - 1)
    for i in range(len(r) - 1):
        x = np.linspace(r[i], r[i + 1], 2 * sub + 1)
        y = np.exp(energy(x - contact, gaps, u)) / x**2
        hstep = (x[-1] - x[0]) / (2 * sub)
        g[i] = hstep / 3 * (y[0] + y[-1] + 4 * y[1:-1:2].sum() + 2 * y[2:-1:2].sum())
    return g


def thomas(lower, diag, upper, rhs):
    n = len(diag)
    c = np.empty(n)
    d = np.empty(n)
    c[0] = upper[0] / diag[0]
    d[0] = rhs[0] / diag[0]
    for i in range(1, n):
        m = diag[i] - lower[i - 1] * c[i - 1]
        c[i] = upper[i] / m if i < n - 1 else 0.0
        d[i] = (rhs[i] - lower[i - 1] * d[i - 1]) / m
    x = np.empty(n)
    x[-1] = d[-1]
    for i in range(n - 2, -1, -1):
        x[i] = d[i] - c[i] * x[i + 1]
    return x


def solve(gaps, u, radius, temperature, viscosity, times, sink_kt, nodes, steps, far, edge=None):
    contact = 2 * radius
    d_rel = BOLTZMANN * temperature / (6 * math.pi * viscosity) * (2 / radius)
    # The sink: the smallest gap where the well is sink_kt deep, beyond the primary minimum.
    h_min = gaps[np.argmin(u)]
    beyond = (gaps >= h_min) & (u <= -sink_kt)
    h0 = gaps[beyond][-1] if beyond.any() else h_min
    # Nodes: log-spaced in gap to 2 radii, then geometric in r to `far` radii.
    h_near = np.geomspace(h0, 2 * radius, nodes)
    r_far = np.geomspace(contact + 2 * radius, contact + far * radius, nodes // 4)[1:]
    r = np.concatenate([contact + h_near, r_far])
    g = face_integrals(r, contact, gaps, u)
    k_ss = 4 * math.pi * d_rel / (g.sum() + 1.0 / r[-1])  # beyond the grid: e^U = 1
    w_fast = 4 * math.pi * d_rel * contact
    # Control volumes about each node (the sink's node 0 is held at c = 0).
    faces = np.concatenate([[r[0]], 0.5 * (r[1:] + r[:-1]), [r[-1]]])
    volume = 4 * math.pi / 3 * (faces[1:] ** 3 - faces[:-1] ** 3)
    expu = np.exp(energy(r - contact, gaps, u))
    # Unknowns chat = c e^U at nodes 1..n-1; conductances 4 pi D / G_i.
    cond = 4 * math.pi * d_rel / g
    mass = volume / expu  # c = chat / e^U
    n = len(r)
    c0 = np.ones(n)
    if edge is not None:
        # The engine's start: pairs placed inside the edge are decided once (captured with their
        # splitting probability, counted apart) and the rest put at the edge.
        k = int((r < contact + edge).sum())  # nodes 0..k-1 inside
        p = splitting(g, k)
        left_over = volume[:k] @ (1.0 - p)
        c0[:k] = 0.0
        c0[k] += left_over / volume[k]
    c0[0] = 0.0
    chat = c0 * expu
    t_end = max(times)
    grid_t = np.concatenate([[0.0], np.geomspace(1e-9 * t_end, t_end, steps)])
    grid_t = np.unique(np.concatenate([grid_t, times]))
    captured = 0.0
    out = {}
    for t_prev, t_next in zip(grid_t[:-1], grid_t[1:]):
        dt = t_next - t_prev
        m = mass[1:] / dt
        left = cond  # the face between nodes i-1 and i, for the unknowns i = 1..n-1
        right = np.concatenate([cond[1:], [0.0]])  # reflecting at the far end
        diag = m + left + right
        off = -cond[1:]  # between unknowns i and i+1
        rhs = m * chat[1:]
        chat[1:] = thomas(off, diag, np.concatenate([off, [0.0]]), rhs)
        captured += cond[0] * chat[1] * dt
        if t_next in times:
            out[t_next] = captured
    placed = volume[1:] @ c0[1:]
    left_in = (mass[1:] * chat[1:]).sum()
    return out, k_ss, w_fast / k_ss, contact, r, g, (placed - left_in, captured)


def splitting(g, k):
    """At nodes 0..k-1, the chance to reach node 0 before node k-1: the face integrals G from
    each node out to k-1 over all of them."""
    to_edge = np.concatenate([np.cumsum(g[: k - 1][::-1])[::-1], [0.0]])
    return to_edge / g[: k - 1].sum()


def inside_share(r, g, contact, edge):
    """Pairs placed inside the edge, per unit density, times their chance to reach the sink
    before the edge (the splitting probability of the same quadrature)."""
    r_edge = contact + edge
    inside = r < r_edge
    k = int(inside.sum())  # nodes 0..k-1 inside
    p = splitting(g, k)
    faces = np.concatenate([[r[0]], 0.5 * (r[1:k] + r[: k - 1]), [r[k - 1]]])
    volume = 4 * math.pi / 3 * (faces[1:] ** 3 - faces[:-1] ** 3)
    return float(volume @ p)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("profile")
    ap.add_argument("--radius", type=float, default=0.5e-6)
    ap.add_argument("--temperature", type=float, default=298.15)
    ap.add_argument("--viscosity", type=float, default=8.9e-4)
    ap.add_argument("--times", default="1,2,4")
    ap.add_argument("--edge-nm", type=float, default=None)
    ap.add_argument("--sink-kt", type=float, default=30.0)
    ap.add_argument("--nodes", type=int, default=1200)
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--far", type=float, default=80.0, help="outer boundary, radii from contact")
    args = ap.parse_args()
    gaps, u = load_profile(args.profile)
    times = [float(t) for t in args.times.split(",")]
    results = {}
    for label, nodes, steps in [("fine", args.nodes, args.steps), ("half nodes", args.nodes // 2, args.steps), ("half steps", args.nodes, args.steps // 2)]:
        out, k_ss, w, contact, r, g, (lost, captured) = solve(gaps, u, args.radius, args.temperature, args.viscosity, times, args.sink_kt, nodes, steps, args.far)
        if args.edge_nm:
            outside, *_ = solve(gaps, u, args.radius, args.temperature, args.viscosity, times, args.sink_kt, nodes, steps, args.far, args.edge_nm * 1e-9)
        results[label] = outside if args.edge_nm else out
        if label == "fine":
            print(f"{args.profile}: W = {w:.4e} (quadrature of the table), k_ss = {k_ss:.4e} m^3/s; mass balance {lost:.4e} against {captured:.4e} captured")
            share = inside_share(r, g, contact, args.edge_nm * 1e-9) if args.edge_nm else None
            for t in times:
                line = f"  t = {t:g} s: captures / (k_ss t) = {out[t] / (k_ss * t):.4f}"
                if share is not None:
                    line += f"; without the pairs placed inside the {args.edge_nm:g} nm edge (decided once, {share / (k_ss * t):.4f}): {(out[t] - share) / (k_ss * t):.4f}, solved from the engine's start {outside[t] / (k_ss * t):.4f}"
                print(line)
            kss = k_ss
    for label in ["half nodes", "half steps"]:
        print(f"  {label}: " + ", ".join(f"t = {t:g} s {results[label][t] / (kss * t):.4f}" for t in times))


if __name__ == "__main__":
    main()
