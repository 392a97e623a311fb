/* Independent reference for reversible wells with many particles (issue 14, item 2): Metropolis
 * Monte Carlo of N hard spheres of radius a in a periodic cube with a linear well
 *     u(h) = -U0 (1 - h / hc) for 0 <= h < hc, 0 beyond, infinite for h < 0 (h the surface gap),
 * the profile of validation::wells' fixed JKR zone (van der Waals and double layer off). Written
 * apart from the engine: equilibrium by single-particle moves, no dynamics. Prints the monomer
 * fraction (particles with no partner within hc), the mean number of partners within hc per
 * particle and the mean cluster size, each with the standard error over blocks.
 *
 *     gcc -O2 -o /tmp/well_cluster_mc tools/well_cluster_mc.c -lm
 *     /tmp/well_cluster_mc N A PHI HC U0_KT SWEEPS SEED
 *
 * e.g. /tmp/well_cluster_mc 400 1e-7 0.03 2e-8 3 40000 1
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

static uint64_t state;
static double uniform(void) { /* xorshift64*, 53-bit mantissa */
    state ^= state >> 12; state ^= state << 25; state ^= state >> 27;
    return (double)((state * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

static int n; static double a, L, hc, u0;
static double *x;

static double wrap(double d) { return d - L * floor(d / L + 0.5); }

/* Energy (kT) of particle i at (px, py, pz) with particles 0..count-1; HUGE_VAL on overlap. */
static double energy_with(int i, double px, double py, double pz, int count) {
    double e = 0.0;
    for (int j = 0; j < count; j++) {
        if (j == i) continue;
        double dx = wrap(px - x[3*j]), dy = wrap(py - x[3*j+1]), dz = wrap(pz - x[3*j+2]);
        double r2 = dx*dx + dy*dy + dz*dz;
        if (r2 >= (2*a + hc) * (2*a + hc)) continue;
        double h = sqrt(r2) - 2*a;
        if (h < 0) return HUGE_VAL;
        e += -u0 * (1.0 - h / hc);
    }
    return e;
}

static double energy(int i, double px, double py, double pz) { return energy_with(i, px, py, pz, n); }

static int find(int *p, int i) { while (p[i] != i) { p[i] = p[p[i]]; i = p[i]; } return i; }

int main(int argc, char **argv) {
    if (argc != 8) { fprintf(stderr, "usage: N A PHI HC U0_KT SWEEPS SEED\n"); return 2; }
    n = atoi(argv[1]); a = atof(argv[2]); double phi = atof(argv[3]); hc = atof(argv[4]);
    u0 = atof(argv[5]); long sweeps = atol(argv[6]); state = 0x9E3779B97F4A7C15ULL ^ (uint64_t)atol(argv[7]) * 0xD1B54A32D192ED03ULL;
    for (int k = 0; k < 10; k++) uniform();
    L = cbrt(n * 4.0 / 3.0 * M_PI * a * a * a / phi);
    x = malloc(sizeof(double) * 3 * n);
    for (int i = 0; i < n; i++) { /* random sequential placement, apart from the others' wells */
        do { x[3*i] = uniform() * L; x[3*i+1] = uniform() * L; x[3*i+2] = uniform() * L; }
        while (energy_with(i, x[3*i], x[3*i+1], x[3*i+2], i) != 0.0);
    }
    double delta = 1.5 * hc; long accepted = 0, tried = 0;
    int *parent = malloc(sizeof(int) * n), *size = malloc(sizeof(int) * n);
    const int blocks = 20; long equil = sweeps / 5, per_block = (sweeps - equil) / blocks;
    double bm[20] = {0}, bp[20] = {0}, bs[20] = {0}; long bc[20] = {0};
    for (long s = 0; s < sweeps; s++) {
        for (int m = 0; m < n; m++) {
            int i = (int)(uniform() * n);
            double px = x[3*i] + (2*uniform() - 1) * delta, py = x[3*i+1] + (2*uniform() - 1) * delta, pz = x[3*i+2] + (2*uniform() - 1) * delta;
            double old = energy(i, x[3*i], x[3*i+1], x[3*i+2]), new = energy(i, px, py, pz);
            tried++;
            if (new == HUGE_VAL) continue;
            if (new <= old || uniform() < exp(old - new)) {
                x[3*i] = px - L * floor(px / L); x[3*i+1] = py - L * floor(py / L); x[3*i+2] = pz - L * floor(pz / L);
                accepted++;
            }
        }
        if (s < equil || s % 5) continue;
        int b = (int)((s - equil) / per_block); if (b >= blocks) b = blocks - 1;
        long partners = 0;
        for (int i = 0; i < n; i++) { parent[i] = i; size[i] = 0; }
        int *deg = calloc(n, sizeof(int));
        for (int i = 0; i < n; i++) for (int j = i + 1; j < n; j++) {
            double dx = wrap(x[3*i] - x[3*j]), dy = wrap(x[3*i+1] - x[3*j+1]), dz = wrap(x[3*i+2] - x[3*j+2]);
            if (dx*dx + dy*dy + dz*dz < (2*a + hc) * (2*a + hc)) {
                deg[i]++; deg[j]++; partners += 2;
                int ri = find(parent, i), rj = find(parent, j); if (ri != rj) parent[ri] = rj;
            }
        }
        int monomers = 0, clusters = 0;
        for (int i = 0; i < n; i++) { monomers += deg[i] == 0; size[find(parent, i)]++; }
        for (int i = 0; i < n; i++) clusters += size[i] > 0;
        free(deg);
        bm[b] += (double)monomers / n; bp[b] += (double)partners / n; bs[b] += (double)n / clusters; bc[b]++;
    }
    double mean[3] = {0}, var[3] = {0};
    for (int b = 0; b < blocks; b++) { bm[b] /= bc[b]; bp[b] /= bc[b]; bs[b] /= bc[b]; mean[0] += bm[b] / blocks; mean[1] += bp[b] / blocks; mean[2] += bs[b] / blocks; }
    for (int b = 0; b < blocks; b++) { var[0] += pow(bm[b] - mean[0], 2); var[1] += pow(bp[b] - mean[1], 2); var[2] += pow(bs[b] - mean[2], 2); }
    for (int k = 0; k < 3; k++) var[k] = sqrt(var[k] / (blocks * (blocks - 1.0)));
    printf("N %d a %g phi %g hc %g U0 %g kT box %g m sweeps %ld acceptance %.3f\n", n, a, phi, hc, u0, L, sweeps, (double)accepted / tried);
    printf("monomer_fraction %.5f +- %.5f partners_per_particle %.5f +- %.5f mean_cluster_size %.5f +- %.5f\n", mean[0], var[0], mean[1], var[1], mean[2], var[2]);
    return 0;
}
