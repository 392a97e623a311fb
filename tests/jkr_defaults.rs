//! The JKR defaults (issue 14 item 3): `flocdem dlvo` with the default `[interactions.jkr]`
//! (zone "continuous", W = A/(12 pi D0^2)) gives the barrier within 1 kT and the Fuchs stability
//! ratio within 20 % of plain DLVO (exact Hamaker vdW down to D0 plus the LSA double layer, no JKR),
//! for four profiles of a = 0.5 um equal spheres, A = 1e-20 J, T = 298.15 K in water. The
//! reference is computed here, independently of flocdem's vdw/edl/dlvo/quadrature code, from the
//! published formulas. `zone = "fixed"` keeps the old 4 nm zone; bad keys exit 2 naming the key.

use std::path::PathBuf;
use std::process::{Command, Output};

// CODATA 2018 (exact SI values, and eps_0).
const KB: f64 = 1.380649e-23;
const E: f64 = 1.602176634e-19;
const NA: f64 = 6.02214076e23;
const EPS0: f64 = 8.8541878128e-12;
const PI: f64 = std::f64::consts::PI;

const A_H: f64 = 1e-20; // J
const RADIUS: f64 = 0.5e-6; // m
const T: f64 = 298.15; // K
const EPS_R: f64 = 78.5; // water, 25 C (flocdem's chemistry default)
const D0: f64 = 0.165e-9; // m, Israelachvili's contact separation

/// The four profiles: ionic strength (mol/L, 1:1 electrolyte) and zeta (V).
const PROFILES: [(f64, f64); 4] = [(0.1, -0.013), (0.1, -0.0215), (0.01, -0.018), (0.001, -0.030)];

fn kt() -> f64 {
    KB * T
}

/// Debye parameter (1/m) of a 1:1 electrolyte of ionic strength `i` mol/L:
/// kappa^2 = 2 n e^2 / (eps_r eps_0 k T), n = 1000 N_A I per m^3.
fn kappa(i: f64) -> f64 {
    let n = 1000.0 * NA * i;
    (2.0 * n * E * E / (EPS_R * EPS0 * kt())).sqrt()
}

/// Exact Hamaker energy of two equal spheres of radius R at gap h (Hamaker 1937):
/// V = -A/6 [2R^2/(h^2+4Rh) + 2R^2/(h+2R)^2 + ln((h^2+4Rh)/(h+2R)^2)].
fn vdw_energy(h: f64) -> f64 {
    let r = RADIUS;
    let x = h * h + 4.0 * r * h;
    let y = (h + 2.0 * r) * (h + 2.0 * r);
    let bracket = 2.0 * r * r / x + 2.0 * r * r / y + (x / y).ln();
    -A_H / 6.0 * bracket
}

/// Its force -dV/dh for equal spheres (s = h + 2R): -(A/6) 64 R^6 / (h^2 (h+4R)^2 s^3).
fn vdw_force(h: f64) -> f64 {
    let r = RADIUS;
    let s = h + 2.0 * r;
    -(A_H / 6.0) * 64.0 * r.powi(6) / (h * h * (h + 4.0 * r).powi(2) * s.powi(3))
}

/// The linear superposition double layer of two equal spheres in its published form (Gregory
/// 1975, J. Colloid Interface Sci. 51, 44; Elimelech et al., Particle Deposition and Aggregation,
/// eq. 3.12): V = 128 pi a1 a2 n k T gamma1 gamma2 exp(-kappa h) / ((a1 + a2) kappa^2),
/// gamma = tanh(z e zeta / (4 k T)).
fn edl_energy(h: f64, i: f64, zeta: f64) -> f64 {
    let n = 1000.0 * NA * i;
    let g = (E * zeta / (4.0 * kt())).tanh();
    let k = kappa(i);
    128.0 * PI * RADIUS * RADIUS * n * kt() * g * g * (-k * h).exp() / (2.0 * RADIUS * k * k)
}

/// Plain DLVO (vdW + EDL) at gap h >= D0.
fn plain_dlvo(h: f64, i: f64, zeta: f64) -> f64 {
    vdw_energy(h) + edl_energy(h, i, zeta)
}

/// Fixed-zone energy: vdW above h_c, below it V(h_c) + P (h - h_c) with the constant JKR force
/// P = (3/2) pi R* W (R* = R/2); the double layer unchanged at every gap.
fn fixed_zone(h: f64, i: f64, zeta: f64, h_c: f64, w: f64) -> f64 {
    let p = 1.5 * PI * (RADIUS / 2.0) * w;
    let attraction = if h >= h_c { vdw_energy(h) } else { vdw_energy(h_c) + p * (h - h_c) };
    attraction + edl_energy(h, i, zeta)
}

/// The highest interior local maximum of V on a fine log grid over [D0, 100 nm] (kT, gap m), or
/// `None` if V has no interior maximum.
fn barrier(v: &dyn Fn(f64) -> f64, extra: &[f64]) -> Option<(f64, f64)> {
    let n = 200_000;
    let mut hs: Vec<f64> = (0..=n).map(|k| D0 * (100e-9 / D0).powf(k as f64 / n as f64)).collect();
    hs.extend_from_slice(extra);
    hs.sort_by(f64::total_cmp);
    let vs: Vec<f64> = hs.iter().map(|&h| v(h) / kt()).collect();
    (1..n).filter(|&k| vs[k] > vs[k - 1] && vs[k] >= vs[k + 1]).map(|k| (vs[k], hs[k])).max_by(|a, b| a.0.total_cmp(&b.0))
}

/// Fuchs W = 2a integral_{2a+h0}^inf exp(V/kT)/r^2 dr = 2a integral_{h0}^inf exp(V/kT)/(2a+h)^2 dh,
/// by 8-point Gauss-Legendre on 6000 log-spaced panels of h from h0 to 1 m (beyond that V = 0
/// and the tail is 2a/(2a + 1 m)), `kinks` added as panel ends. Returns ln W (the exponent is
/// shifted by the largest V/kT met, so large barriers do not overflow).
fn ln_fuchs(v: &dyn Fn(f64) -> f64, h0: f64, kinks: &[f64]) -> f64 {
    const X: [f64; 4] = [0.1834346424956498, 0.525_532_409_916_329, 0.7966664774136267, 0.9602898564975363];
    const WT: [f64; 4] = [0.362_683_783_378_362, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763];
    let (n, h_max) = (6000, 1.0);
    let mut ends: Vec<f64> = (0..=n).map(|k| h0 * (h_max / h0).powf(k as f64 / n as f64)).collect();
    ends.extend(kinks.iter().copied().filter(|&h| h > h0 && h < h_max));
    ends.sort_by(f64::total_cmp);
    let d = 2.0 * RADIUS;
    let mut nodes = Vec::new();
    for w in ends.windows(2) {
        let (m, r) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
        for (x, wt) in X.iter().zip(WT) {
            for s in [-1.0, 1.0] {
                let h = m + s * x * r;
                nodes.push((v(h) / kt(), wt * r * d / ((d + h) * (d + h))));
            }
        }
    }
    let shift = nodes.iter().map(|n| n.0).fold(0.0, f64::max);
    let sum: f64 = nodes.iter().map(|(e, w)| w * (e - shift).exp()).sum::<f64>() + (-shift).exp() * d / (d + h_max);
    shift + sum.ln()
}

/// What `flocdem dlvo` says about the barrier (kT, gap m, at contact) and ln W.
#[derive(Debug)]
struct Said {
    barrier: Option<(f64, f64, bool)>,
    ln_w: f64,
    zone_line: String,
}

fn scene_text(i: f64, zeta: f64, jkr: &str) -> String {
    format!(
        "[[species]]\nname = \"cells\"\ncount = 2\nvolume_fraction = 0.01\nradius = {RADIUS:e}\ndensity = 1080.0\n\
         [fluid]\ntemperature = {T}\n\
         [chemistry]\nionic_strength_mol_per_l = {i}\nrelative_permittivity = {EPS_R}\n\
         [chemistry.species.cells]\nzeta = {zeta}\n\
         [interactions]\n[interactions.vdw]\nhamaker_constant = {A_H:e}\n[interactions.jkr]\n{jkr}\n"
    )
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flocdem_jkr_defaults_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn dlvo_output(name: &str, text: &str) -> Output {
    let dir = scratch(name);
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_flocdem")).arg("dlvo").arg(&path).output().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    out
}

fn dlvo(name: &str, text: &str) -> Said {
    let out = dlvo_output(name, text);
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{name}: {}\n{stdout}", String::from_utf8_lossy(&out.stderr));
    let line = |prefix: &str| {
        stdout.lines().find(|l| l.starts_with(prefix)).unwrap_or_else(|| panic!("{name}: no `{prefix}` in\n{stdout}"))
    };
    let b = line("barrier: ");
    let barrier = if b == "barrier: none" {
        None
    } else {
        let words: Vec<&str> = b.split_whitespace().collect();
        let kt: f64 = words[1].parse().unwrap();
        let at_contact = b.contains("at contact");
        let nm: f64 = if at_contact {
            b.split("(gap ").nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap()
        } else {
            words[5].parse().unwrap()
        };
        Some((kt, nm * 1e-9, at_contact))
    };
    let w = line("Fuchs stability ratio W: ");
    let log10: f64 = w.split("log10 W = ").nth(1).unwrap().trim_end_matches(')').parse().unwrap();
    Said { barrier, ln_w: log10 * std::f64::consts::LN_10, zone_line: line("JKR zone ").to_string() }
}

#[test]
fn the_default_jkr_zone_leaves_the_dlvo_barrier_and_stability_ratio_as_plain_dlvo_gives_them() {
    let mut report = Vec::new();
    for (k, &(i, zeta)) in PROFILES.iter().enumerate() {
        let said = dlvo(&format!("default{k}"), &scene_text(i, zeta, ""));
        let v = |h: f64| plain_dlvo(h, i, zeta);
        let expected = barrier(&v, &[]);
        let ln_w = ln_fuchs(&v, D0, &[]);
        let label = format!("{} mM, {} mV", i * 1e3, zeta * 1e3);
        match (said.barrier, expected) {
            (None, None) => {}
            (Some((b, h, contact)), Some((eb, eh))) => {
                assert!(!contact, "{label}: flocdem puts the barrier at contact: {said:?}");
                assert!((b - eb).abs() < 1.0, "{label}: barrier {b} kT against plain DLVO {eb} kT");
                assert!((h - eh).abs() < 0.05e-9, "{label}: barrier at {h} m against {eh} m");
            }
            (s, e) => panic!("{label}: flocdem barrier {s:?}, plain DLVO {e:?}"),
        }
        assert!((said.ln_w - ln_w).abs() < 0.2f64.ln_1p(), "{label}: ln W {} against plain DLVO {ln_w}", said.ln_w);
        assert!(said.zone_line.starts_with("JKR zone continuous: h_c 0.19"), "{label}: {}", said.zone_line);
        assert!(said.zone_line.contains("W_adh 9.74"), "{label}: {}", said.zone_line);
        report.push(format!("{label}: {expected:?} ln W {ln_w:.3}; flocdem {said:?}"));
    }
    eprintln!("{}", report.join("\n"));
}

#[test]
fn the_fixed_zone_keeps_the_4_nm_zone_of_the_reference_study() {
    // Before this change the default was this zone (h_c = 4 nm, W continuous with vdW there);
    // main's `flocdem dlvo` gave 27.3 kT at contact and W 3.7e12 at 100 mM, -13 mV (issue 14),
    // and with a given W = 1e-3 J/m^2 at 10.3 mM, -18 mV the 4 nm cusp halving the 38.3 kT
    // barrier to 20.8 kT. Both are checked against the fixed-zone profile written out here.
    let h_c = 4e-9;
    let w_continuous = -vdw_force(h_c) / (1.5 * PI * RADIUS / 2.0);
    assert!((w_continuous - 2.18e-5).abs() < 0.01e-5, "{w_continuous}");

    // 100 mM, -13 mV, default W of the fixed zone: repulsive all the way in.
    let (i, zeta) = (0.1, -0.013);
    let said = dlvo("fixed_default", &scene_text(i, zeta, "zone = \"fixed\""));
    let v = |h: f64| fixed_zone(h, i, zeta, h_c, w_continuous);
    let (b, h, contact) = said.barrier.expect("a barrier");
    assert!(contact, "{said:?}");
    assert!((h - D0).abs() < 1e-15);
    assert!((b - v(D0) / kt()).abs() < 0.05, "{b} kT against {} kT", v(D0) / kt());
    assert!((b - 27.3).abs() < 0.1, "{b}");
    // flocdem's Fuchs integral runs down to contact h = 0 (u = 1) with the law continued below
    // D0; here that matters (the integrand peaks at contact), so the reference does too.
    let ln_w = ln_fuchs(&v, 1e-15, &[D0, h_c]);
    assert!((said.ln_w - ln_w).abs() < 0.2f64.ln_1p(), "ln W {} against {ln_w}", said.ln_w);
    assert!((said.ln_w / std::f64::consts::LN_10 - 12.57).abs() < 0.01, "{}", said.ln_w);
    assert!(said.zone_line.starts_with("JKR zone fixed: h_c 4.0000 nm, W_adh 2.17"), "{}", said.zone_line);

    // 10.3 mM, -18 mV, W = 1e-3 J/m^2: the barrier is the cusp at h_c, about half plain DLVO's.
    let (i, zeta) = (0.0103, -0.018);
    let said = dlvo("fixed_given", &scene_text(i, zeta, "zone = \"fixed\"\nwork_of_adhesion = 1e-3"));
    let v = |h: f64| fixed_zone(h, i, zeta, h_c, 1e-3);
    let (eb, eh) = barrier(&v, &[h_c]).unwrap();
    let (b, h, contact) = said.barrier.expect("a barrier");
    assert!(!contact && (h - h_c).abs() < 1e-12 && (eh - h_c).abs() < 1e-12, "{said:?} against {eh}");
    assert!((b - eb).abs() < 0.05 && (b - 20.84).abs() < 0.05, "{b} kT against {eb} kT");
    let plain = barrier(&|h| plain_dlvo(h, i, zeta), &[]).unwrap();
    assert!((plain.0 - 38.3).abs() < 0.1, "{plain:?}");
    assert!(said.zone_line.contains(&format!("(plain DLVO: {:.2}", plain.0)), "{}", said.zone_line);
    let ln_w = ln_fuchs(&v, D0, &[h_c]);
    assert!((said.ln_w - ln_w).abs() < 0.2f64.ln_1p(), "ln W {} against {ln_w}", said.ln_w);

    // A cutoff_gap without a zone means the fixed zone (old scenes keep their meaning).
    let said = dlvo("cutoff_only", &scene_text(i, zeta, "cutoff_gap = 4e-9\nwork_of_adhesion = 1e-3"));
    assert!((said.barrier.unwrap().0 - 20.84).abs() < 0.05, "{said:?}");
    assert!(said.zone_line.starts_with("JKR zone fixed"), "{}", said.zone_line);
}

#[test]
fn a_given_work_of_adhesion_moves_the_continuous_zone() {
    // W = 1e-4 J/m^2: h_c where (3/2) pi R* W = |F_vdW|, by bisection here too.
    let w = 1e-4;
    let p = 1.5 * PI * (RADIUS / 2.0) * w;
    let (mut lo, mut hi) = (D0, 100e-9);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if -vdw_force(mid) > p { lo = mid } else { hi = mid }
    }
    let said = dlvo("given_w", &scene_text(0.01, -0.018, &format!("work_of_adhesion = {w}")));
    let expected = format!("JKR zone continuous: h_c {:.4} nm, W_adh 1.0000e-4", lo * 1e9);
    assert!(said.zone_line.starts_with(&expected), "{} against {expected}", said.zone_line);
}

/// Runs `flocdem dlvo` on a scene whose `[interactions]` body is `interactions`; expects exit 2
/// and one stderr line containing each of `needles`.
fn refused(name: &str, interactions: &str, needles: &[&str]) {
    let text = format!(
        "[[species]]\nname = \"cells\"\ncount = 2\nvolume_fraction = 0.01\nradius = 0.5e-6\ndensity = 1080.0\n[interactions]\n{interactions}\n"
    );
    let out = dlvo_output(name, &text);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{name}: {stderr}");
    for n in needles {
        assert!(stderr.contains(n), "{name}: `{n}` not in {stderr}");
    }
}

#[test]
fn bad_jkr_keys_exit_2_with_one_line_naming_the_key() {
    refused("zone_value", "[interactions.jkr]\nzone = \"sticky\"", &["interactions.jkr.zone", "sticky", "\"continuous\"", "\"fixed\""]);
    refused(
        "cutoff_with_continuous",
        "[interactions.jkr]\nzone = \"continuous\"\ncutoff_gap = 4e-9",
        &["interactions.jkr.cutoff_gap", "zone = \"fixed\""],
    );
    refused(
        "continuous_without_vdw",
        "[interactions.vdw]\nenabled = false\n[interactions.jkr]\nwork_of_adhesion = 1e-3",
        &["interactions.jkr.zone", "interactions.vdw.enabled"],
    );
    refused("zone_type", "[interactions.jkr]\nzone = 4", &["zone"]);
    // With vdW off, the fixed zone with a given W is still allowed.
    let ok = dlvo_output(
        "fixed_without_vdw",
        "[[species]]\nname = \"cells\"\ncount = 2\nvolume_fraction = 0.01\nradius = 0.5e-6\ndensity = 1080.0\n[interactions]\n[interactions.vdw]\nenabled = false\n[interactions.jkr]\nzone = \"fixed\"\nwork_of_adhesion = 1e-3\n",
    );
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
}

#[test]
fn the_resolved_scene_records_zone_w_source_and_h_c_and_loads_back_to_the_same_law() {
    use flocdem::scene::{ResolvedScene, Scene};
    use std::path::Path;
    let file = Path::new("scene.toml");
    let two_species = "[[species]]\nname = \"big\"\ncount = 2\nvolume_fraction = 0.01\nradius = 0.5e-6\ndensity = 1080.0\n\
                       [[species]]\nname = \"small\"\ncount = 2\nvolume_fraction = 0.00064\nradius = 0.2e-6\ndensity = 1080.0\n\
                       [run]\nsteps = 1\n[interactions]\n[interactions.jkr]\n";
    for (jkr, zone, source) in [
        ("", "continuous", "hamaker_surface_energy"),
        ("work_of_adhesion = 1e-3", "continuous", "given"),
        ("zone = \"fixed\"", "fixed", "continuous_with_vdw"),
        ("cutoff_gap = 2e-9\nwork_of_adhesion = 1e-3", "fixed", "given"),
    ] {
        let written = Scene::parse(&format!("{two_species}{jkr}\n"), file).unwrap();
        let resolved = written.resolve(file).unwrap();
        let text = written.resolved_text(&resolved, file).unwrap();
        assert!(text.contains(&format!("zone = \"{zone}\"")), "{jkr}: {text}");
        assert_eq!(text.contains("\ncutoff_gap = "), zone == "fixed", "{jkr}: {text}");
        assert!(text.contains(&format!("# work_of_adhesion_source = \"{source}\"")), "{jkr}: {text}");
        assert_eq!(text.matches("# jkr_cutoff_gap_m = ").count(), 3, "{jkr}: {text}");
        assert_eq!(text.matches("# work_of_adhesion_j_per_m2 = ").count(), 3, "{jkr}: {text}");
        let laws = |s: &ResolvedScene| {
            let inter = s.surface_interactions().unwrap().1.unwrap();
            inter.pairs.iter().map(|p| (p.law, p.jkr_cutoff_gap_m, p.work_of_adhesion_j_per_m2)).collect::<Vec<_>>()
        };
        let again = Scene::parse(&text, file).unwrap().resolve(file).unwrap();
        assert_eq!(laws(&again), laws(&resolved), "{jkr}");
        // The continuous zone's h_c is per species pair (radius dependent, by O(h_c/R)).
        if zone == "continuous" {
            let gaps: Vec<f64> = laws(&resolved).iter().map(|l| l.1.unwrap()).collect();
            assert!(gaps[0] != gaps[1] && (gaps[0] / gaps[1] - 1.0).abs() < 1e-2, "{gaps:?}");
        }
    }
}
