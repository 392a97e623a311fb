//! The total DLVO pair interaction (van der Waals, or JKR below h_c, plus the double layer) and
//! what a user reads off it: barrier, secondary minimum, Fuchs stability ratio, the cutoff gap,
//! and the `flocdem dlvo` report (with what the JKR adhesion zone does against plain DLVO,
//! [`AdhesionZoneEffect`]) and profile CSV.
//!
//! Length: over 500 lines because the pair law and the `flocdem dlvo` report built on it
//! (features, Fuchs W, the JKR zone against plain DLVO, the CSV) live together; the report,
//! from [`DlvoReport`] on, is the part to split out.

use std::fmt;
use std::io::Write;
use std::path::Path;

use super::edl::DoubleLayer;
use super::jkr::{AdhesionZone, AdhesiveVdw};
use super::pair::PairLaw;
use super::quadrature;
use super::vdw::{CONTACT_SEPARATION, VanDerWaals};
use crate::constants::BOLTZMANN;
use crate::error::Error;

/// The attractive part of the pair law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Attraction {
    /// Van der Waals at every gap (held constant below its minimum gap).
    Vdw(VanDerWaals),
    /// Van der Waals above h_c (if on), JKR adhesion below.
    Adhesive(AdhesiveVdw),
}

impl Attraction {
    fn force(&self, h: f64, ri: f64, rj: f64) -> f64 {
        match self {
            Attraction::Vdw(v) => v.force(h, ri, rj),
            Attraction::Adhesive(a) => a.force(h, ri, rj),
        }
    }

    fn energy(&self, h: f64, ri: f64, rj: f64) -> f64 {
        match self {
            Attraction::Vdw(v) => v.energy(h, ri, rj),
            Attraction::Adhesive(a) => a.energy(h, ri, rj),
        }
    }

    /// The JKR cutoff gap h_c of this species pair's law (m), if JKR is on: the given one
    /// (fixed zone) or the one of the pair's nominal radii (continuous zone).
    pub fn jkr_cutoff_gap(&self) -> Option<f64> {
        match self {
            Attraction::Vdw(_) => None,
            Attraction::Adhesive(a) => Some(a.cutoff_gap),
        }
    }

    /// The van der Waals law, if on.
    pub fn vdw(&self) -> Option<VanDerWaals> {
        match self {
            Attraction::Vdw(v) => Some(*v),
            Attraction::Adhesive(a) => a.vdw,
        }
    }
}

/// The surface interaction of one species pair: attraction plus double layer, each optional.
/// A model switched off is `None` and is never evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlvoPair {
    pub attraction: Option<Attraction>,
    pub double_layer: Option<DoubleLayer>,
}

impl PairLaw for DlvoPair {
    fn force(&self, h: f64, ri: f64, rj: f64) -> f64 {
        self.attraction.map_or(0.0, |a| a.force(h, ri, rj)) + self.double_layer.map_or(0.0, |e| e.force(h, ri, rj))
    }

    fn energy(&self, h: f64, ri: f64, rj: f64) -> f64 {
        self.attraction.map_or(0.0, |a| a.energy(h, ri, rj)) + self.double_layer.map_or(0.0, |e| e.energy(h, ri, rj))
    }
}

impl DlvoPair {
    /// True when some model is on; a pair with none is never evaluated by the engine.
    pub fn is_active(&self) -> bool {
        self.attraction.is_some() || self.double_layer.is_some()
    }

    /// Gap (m) below which an attractive pair is bonded: the JKR cutoff h_c with JKR on, else the
    /// van der Waals contact separation (0.165 nm).
    pub fn bond_gap(&self) -> f64 {
        self.attraction.and_then(|a| a.jkr_cutoff_gap()).unwrap_or(CONTACT_SEPARATION)
    }

    /// |F_attraction| + |F_double layer| at gap h (N): an upper bound on |F| that decreases
    /// with the gap beyond h_c, since each part does.
    pub fn force_bound(&self, h: f64, ri: f64, rj: f64) -> f64 {
        self.attraction.map_or(0.0, |a| a.force(h, ri, rj).abs())
            + self.double_layer.map_or(0.0, |e| e.force(h, ri, rj).abs())
    }
}

/// The default force tolerance (N) for the cutoff: 1e-3 k_B T per Debye length. Beyond the
/// cutoff an exponential (double-layer) tail then holds at most 1e-3 k_B T of energy
/// (integral of F_c exp(-kappa x) = F_c/kappa), a thousandth of the thermal energy that decides
/// whether a barrier is crossed.
pub fn default_force_tolerance(temperature: f64, debye_length: f64) -> f64 {
    1e-3 * BOLTZMANN * temperature / debye_length
}

/// The gap (m) beyond which |F| stays below `tolerance` (N) for radii `ri`, `rj`, or `None` if
/// no model is on. Found by bisection on the decreasing bound [`DlvoPair::force_bound`] beyond
/// h_c (so "stays below" is guaranteed, not sampled); never less than h_c when JKR is on.
/// For a polydisperse species pair pass its largest radii: both laws grow with the radii.
pub fn cutoff_gap(pair: &DlvoPair, ri: f64, rj: f64, tolerance: f64) -> Option<f64> {
    if !pair.is_active() {
        return None;
    }
    let floor = pair.attraction.and_then(|a| a.jkr_cutoff_gap()).unwrap_or(0.0).max(CONTACT_SEPARATION);
    let excess = |h: f64| pair.force_bound(h, ri, rj) - tolerance;
    if excess(floor) <= 0.0 {
        return Some(floor);
    }
    let mut hi = 2.0 * floor;
    while excess(hi) > 0.0 {
        hi *= 2.0;
        if hi > 1.0 {
            return Some(hi); // a metre: unreachable for colloids; keep finite rather than loop.
        }
    }
    let mut lo = hi / 2.0;
    while hi - lo > 1e-12 * hi {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    Some(hi)
}

/// A stationary point of the energy profile.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Extremum {
    /// Surface gap (m).
    pub gap_m: f64,
    /// Energy there (J).
    pub energy_j: f64,
    /// Energy there in units of k_B T.
    pub energy_kt: f64,
}

/// The stationary points of V on [h_lo, h_hi]: (gap, true for a maximum). Sign changes of F on a
/// log grid of 4000 points, each refined by bisection to round-off.
pub fn stationary_points(pair: &DlvoPair, ri: f64, rj: f64, h_lo: f64, h_hi: f64) -> Vec<(f64, bool)> {
    let n = 4000;
    let ratio = (h_hi / h_lo).ln() / n as f64;
    let grid: Vec<f64> = (0..=n).map(|k| h_lo * (ratio * k as f64).exp()).collect();
    let mut found = Vec::new();
    for w in grid.windows(2) {
        let (f0, f1) = (pair.force(w[0], ri, rj), pair.force(w[1], ri, rj));
        if f0 == 0.0 || f0.signum() == f1.signum() {
            continue;
        }
        // V has a maximum where F goes from attractive (<0) to repulsive (>0) outwards.
        let is_max = f0 < 0.0;
        let (mut lo, mut hi) = (w[0], w[1]);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if pair.force(mid, ri, rj).signum() == f0.signum() { lo = mid } else { hi = mid }
        }
        found.push((0.5 * (lo + hi), is_max));
    }
    found
}

/// The features of an energy profile, as a pair coming in from large gaps meets them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ProfileFeatures {
    /// The deepest well inside the barrier: an interior minimum, or the contact end h_lo if V
    /// still falls there. `None` when the barrier is at contact.
    pub primary_minimum: Option<Extremum>,
    /// The highest maximum with a well inside it, or the contact end when V rises all the way to
    /// contact and ends above zero (`barrier_at_contact`).
    pub barrier: Option<Extremum>,
    pub barrier_at_contact: bool,
    /// The deepest minimum beyond the barrier.
    pub secondary_minimum: Option<Extremum>,
}

/// Primary well, barrier and secondary minimum of V on [h_lo, h_hi]. The contact end h_lo counts
/// as a minimum where F(h_lo) < 0 (V still falling) and as a maximum where F(h_lo) > 0: JKR
/// replaces the diverging vdW near contact, so the double layer can win there.
/// Rule: the barrier is the highest maximum that has a minimum inside it (at a smaller gap), or
/// the contact end itself if V rises to it and ends above zero (touching then costs energy the
/// pair does not have: the profile is repulsive all the way in); the primary minimum is the
/// deepest minimum inside the barrier (the deepest overall if there is none); the secondary
/// minimum the deepest beyond it.
pub fn profile_features(pair: &DlvoPair, ri: f64, rj: f64, temperature: f64, h_lo: f64, h_hi: f64) -> ProfileFeatures {
    let kt = BOLTZMANN * temperature;
    let at = |h: f64| {
        let e = pair.energy(h, ri, rj);
        Extremum { gap_m: h, energy_j: e, energy_kt: e / kt }
    };
    let points = stationary_points(pair, ri, rj, h_lo, h_hi);
    let mut minima: Vec<Extremum> = points.iter().filter(|p| !p.1).map(|p| at(p.0)).collect();
    let maxima: Vec<Extremum> = points.iter().filter(|p| p.1).map(|p| at(p.0)).collect();
    let contact = at(h_lo);
    let rising_to_contact = pair.force(h_lo, ri, rj) > 0.0;
    if !rising_to_contact {
        minima.push(contact);
    }
    let deepest = |list: &[Extremum], lo: f64, hi: f64| {
        list.iter()
            .filter(|e| e.gap_m > lo && e.gap_m < hi)
            .copied()
            .min_by(|a, b| a.energy_j.total_cmp(&b.energy_j))
    };
    let mut candidates: Vec<Extremum> =
        maxima.iter().filter(|m| minima.iter().any(|n| n.gap_m < m.gap_m)).copied().collect();
    if rising_to_contact && contact.energy_j > 0.0 {
        candidates.push(contact);
    }
    let barrier = candidates.into_iter().max_by(|a, b| a.energy_j.total_cmp(&b.energy_j));
    match barrier {
        Some(b) => ProfileFeatures {
            primary_minimum: deepest(&minima, f64::NEG_INFINITY, b.gap_m),
            barrier: Some(b),
            barrier_at_contact: b.gap_m == h_lo,
            secondary_minimum: deepest(&minima, b.gap_m, f64::INFINITY),
        },
        None => ProfileFeatures {
            primary_minimum: deepest(&minima, f64::NEG_INFINITY, f64::INFINITY),
            barrier: None,
            barrier_at_contact: false,
            secondary_minimum: None,
        },
    }
}

/// Fuchs stability ratio, natural log and value (W may exceed f64 for barriers above ~700 k_B T;
/// `w` is then infinite while `ln_w` stays finite).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StabilityRatio {
    pub ln_w: f64,
    pub w: f64,
}

/// Fuchs stability ratio of a pair with radii summing to `sum_radii` (m), general (polydisperse)
/// form W = (ri + rj) integral_{ri+rj}^inf exp(V(s)/kT)/s^2 ds (Fuchs 1934; Russel, Saville and
/// Schowalter, Colloidal Dispersions, eq. 8.2.3), `energy` giving V (J) of the gap h = s - ri - rj.
///
/// With u = (ri+rj)/s the integral is W = integral_0^1 exp(V/kT) du over a finite interval;
/// u = 0 (infinite gap) and u = 1 (contact) are never evaluated. `gap_breakpoints` (m) are gaps
/// where the integrand has a peak or kink (barrier, h_c); they become subdivision points.
/// The exponent is shifted by the largest V/kT seen, so large barriers do not overflow.
/// Relative accuracy `rel_tol` (1e-10 is reached in practice).
pub fn fuchs_stability_ratio(
    energy: &dyn Fn(f64) -> f64,
    sum_radii: f64,
    temperature: f64,
    gap_breakpoints: &[f64],
    rel_tol: f64,
) -> Result<StabilityRatio, String> {
    let kt = BOLTZMANN * temperature;
    let gap_of = |u: f64| sum_radii * (1.0 / u - 1.0);
    let mut points: Vec<f64> = vec![0.0, 1.0];
    // Log-spaced gaps from 1e-4 to 1e2 (ri+rj) keep the first pass from stepping over features.
    for k in 0..=60 {
        let h = sum_radii * 10f64.powf(-4.0 + 6.0 * k as f64 / 60.0);
        points.push(sum_radii / (sum_radii + h));
    }
    for &h in gap_breakpoints {
        if h > 0.0 && h.is_finite() {
            points.push(sum_radii / (sum_radii + h));
        }
    }
    points.sort_by(f64::total_cmp);
    points.dedup();
    let shift = points
        .iter()
        .filter(|&&u| u > 0.0 && u < 1.0)
        .map(|&u| energy(gap_of(u)) / kt)
        .fold(0.0_f64, f64::max);
    let mut integrand = |u: f64| (energy(gap_of(u)) / kt - shift).exp();
    let r = quadrature::integrate(&mut integrand, &points, 0.0, rel_tol, 20_000)?;
    let ln_w = shift + r.value.ln();
    Ok(StabilityRatio { ln_w, w: ln_w.exp() })
}

/// One row of the profile CSV.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ProfilePoint {
    pub gap_m: f64,
    #[serde(rename = "force_N")]
    pub force_n: f64,
    #[serde(rename = "energy_kT")]
    pub energy_kt: f64,
}

/// Gaps (m) for the profile: 400 log-spaced from `h_lo` to `h_cut` (resolving the contact
/// region and the barrier, whose width scales with the gap), merged with a linear grid of
/// spacing `resolution` (at most 4000 points) up to `h_cut`, plus the `extra` gaps, sorted.
pub fn profile_gaps(h_lo: f64, h_cut: f64, resolution: f64, extra: &[f64]) -> Vec<f64> {
    let mut gaps = Vec::new();
    let n_log = 400;
    for k in 0..=n_log {
        gaps.push(h_lo * (h_cut / h_lo).powf(k as f64 / n_log as f64));
    }
    let n_lin = ((h_cut / resolution).ceil() as usize).clamp(1, 4000);
    gaps.extend((1..=n_lin).map(|k| h_cut * k as f64 / n_lin as f64).filter(|&h| h > h_lo));
    gaps.extend(extra.iter().copied().filter(|h| *h >= h_lo && *h <= h_cut));
    gaps.sort_by(f64::total_cmp);
    gaps.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
    gaps
}

/// What the `dlvo` report states besides the profile: the pair and its chemistry.
#[derive(Debug, Clone, PartialEq)]
pub struct PairContext {
    pub species_i: String,
    pub species_j: String,
    /// Zeta potentials used (V).
    pub zeta_i_v: f64,
    pub zeta_j_v: f64,
    /// Debye length (m).
    pub debye_length_m: f64,
}

/// The `flocdem dlvo` result for one pair.
#[derive(Debug, Clone, PartialEq)]
pub struct DlvoReport {
    pub context: PairContext,
    pub radius_i_m: f64,
    pub radius_j_m: f64,
    pub temperature_k: f64,
    /// JKR work of adhesion in effect (J/m^2), if JKR is on.
    pub work_of_adhesion_j_per_m2: Option<f64>,
    /// What the JKR zone does to the barrier and W, if JKR is on.
    pub adhesion_zone: Option<AdhesionZoneEffect>,
    /// Primary well, barrier, secondary minimum ([`profile_features`]).
    pub features: ProfileFeatures,
    pub stability_ratio: StabilityRatio,
    /// Force tolerance (N) and the cutoff gap (m) it gives.
    pub force_tolerance_n: f64,
    pub cutoff_gap_m: f64,
    pub profile: Vec<ProfilePoint>,
}

/// What the JKR adhesion zone of a pair does: its h_c and W, and the barrier and stability
/// ratio of plain DLVO (vdW down to D0 plus the double layer, no JKR) to set against the law's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdhesionZoneEffect {
    pub zone: AdhesionZone,
    /// h_c (m).
    pub cutoff_gap_m: f64,
    /// W (J/m^2).
    pub work_of_adhesion_j_per_m2: f64,
    /// Plain DLVO's features and Fuchs W; `None` when vdW is off (no plain DLVO to compare).
    pub plain_dlvo: Option<(ProfileFeatures, StabilityRatio)>,
}

/// Profile features on [D0, cutoff] and the Fuchs W of `pair`, with the gaps that mark its
/// features (for the profile grid), `lambda` the Debye length (m).
fn features_and_stability(
    pair: &DlvoPair,
    ri: f64,
    rj: f64,
    temperature: f64,
    force_tolerance: f64,
    lambda: f64,
) -> Result<(ProfileFeatures, StabilityRatio, f64, Vec<f64>), Error> {
    let h_lo = CONTACT_SEPARATION;
    let h_cut = cutoff_gap(pair, ri, rj, force_tolerance).unwrap_or(10.0 * lambda).max(2.0 * h_lo);
    let features = profile_features(pair, ri, rj, temperature, h_lo, h_cut);
    let jkr_gap = pair.attraction.and_then(|a| a.jkr_cutoff_gap());
    let mut breakpoints: Vec<f64> = [
        features.barrier.map(|b| b.gap_m),
        features.secondary_minimum.map(|m| m.gap_m),
        features.primary_minimum.map(|m| m.gap_m),
        jkr_gap,
    ]
    .into_iter()
    .flatten()
    .collect();
    breakpoints.extend((1..=20).map(|k| k as f64 * lambda));
    let stability_ratio = fuchs_stability_ratio(&|h| pair.energy(h, ri, rj), ri + rj, temperature, &breakpoints, 1e-10)
        .map_err(|e| Error::Runtime(format!("Fuchs stability ratio: {e}")))?;
    Ok((features, stability_ratio, h_cut, breakpoints))
}

/// Analyses `pair` for radii `ri`, `rj` at `temperature` (K): barrier and secondary minimum
/// between the contact separation (0.165 nm) and the cutoff gap for `force_tolerance` (N), the
/// Fuchs stability ratio, and the profile on [`profile_gaps`] (linear spacing a twentieth of
/// the smaller of the Debye length and h_c).
pub fn dlvo_report(
    pair: &DlvoPair,
    ri: f64,
    rj: f64,
    temperature: f64,
    force_tolerance: f64,
    context: PairContext,
) -> Result<DlvoReport, Error> {
    let kt = BOLTZMANN * temperature;
    let h_lo = CONTACT_SEPARATION;
    let lambda = context.debye_length_m;
    let (features, stability_ratio, h_cut, breakpoints) =
        features_and_stability(pair, ri, rj, temperature, force_tolerance, lambda)?;
    let jkr_gap = pair.attraction.and_then(|a| a.jkr_cutoff_gap());
    let adhesion_zone = match pair.attraction {
        Some(Attraction::Adhesive(a)) => {
            let plain_dlvo = match a.vdw {
                Some(v) => {
                    let plain = DlvoPair { attraction: Some(Attraction::Vdw(v)), double_layer: pair.double_layer };
                    let (f, w, _, _) = features_and_stability(&plain, ri, rj, temperature, force_tolerance, lambda)?;
                    Some((f, w))
                }
                None => None,
            };
            Some(AdhesionZoneEffect {
                zone: a.zone,
                cutoff_gap_m: a.cutoff_gap,
                work_of_adhesion_j_per_m2: a.work_of_adhesion(ri, rj),
                plain_dlvo,
            })
        }
        _ => None,
    };
    let resolution = jkr_gap.map_or(lambda, |g| g.min(lambda)) / 20.0;
    let profile = profile_gaps(h_lo, h_cut, resolution, &breakpoints)
        .into_iter()
        .map(|h| ProfilePoint { gap_m: h, force_n: pair.force(h, ri, rj), energy_kt: pair.energy(h, ri, rj) / kt })
        .collect::<Vec<_>>();
    if let Some(bad) = profile.iter().find(|p| !p.force_n.is_finite() || !p.energy_kt.is_finite()) {
        return Err(Error::Runtime(format!("the DLVO profile is not finite at gap {} m", bad.gap_m)));
    }
    let work_of_adhesion_j_per_m2 = match pair.attraction {
        Some(Attraction::Adhesive(a)) => Some(a.work_of_adhesion(ri, rj)),
        _ => None,
    };
    Ok(DlvoReport {
        context,
        radius_i_m: ri,
        radius_j_m: rj,
        temperature_k: temperature,
        work_of_adhesion_j_per_m2,
        adhesion_zone,
        features,
        stability_ratio,
        force_tolerance_n: force_tolerance,
        cutoff_gap_m: h_cut,
        profile,
    })
}

/// Writes `gap_m,force_N,energy_kT` to `path` atomically (a temporary file in the same folder,
/// then renamed), so a failed run never leaves half a file.
pub fn write_profile_csv(path: &Path, profile: &[ProfilePoint]) -> Result<(), Error> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "profile".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| -> Result<(), Error> {
        let file = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, e))?;
        let mut w = csv::Writer::from_writer(std::io::BufWriter::new(file));
        for p in profile {
            w.serialize(p).map_err(|e| Error::io(&tmp, std::io::Error::other(e)))?;
        }
        let mut inner = w.into_inner().map_err(|e| Error::io(&tmp, std::io::Error::other(e.to_string())))?;
        inner.flush().map_err(|e| Error::io(&tmp, e))?;
        inner.get_ref().sync_all().map_err(|e| Error::io(&tmp, e))?;
        Ok(())
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(e);
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

impl fmt::Display for DlvoReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.context;
        writeln!(
            f,
            "pair: {} - {} (radii {:.4e} m, {:.4e} m, T = {} K)",
            c.species_i, c.species_j, self.radius_i_m, self.radius_j_m, self.temperature_k
        )?;
        writeln!(f, "Debye length: {:.4} nm", c.debye_length_m * 1e9)?;
        writeln!(f, "zeta: {:.2} mV, {:.2} mV", c.zeta_i_v * 1e3, c.zeta_j_v * 1e3)?;
        if let Some(w) = self.work_of_adhesion_j_per_m2 {
            writeln!(f, "JKR work of adhesion: {w:.4e} J/m2")?;
        }
        let ft = &self.features;
        match ft.primary_minimum {
            Some(m) => writeln!(f, "primary minimum: {:.4} kT at gap {:.4} nm", m.energy_kt, m.gap_m * 1e9)?,
            None => writeln!(f, "primary minimum: none (the energy rises towards contact)")?,
        }
        match ft.barrier {
            Some(b) if ft.barrier_at_contact => writeln!(
                f,
                "barrier: {:.4} kT at contact (gap {:.4} nm): repulsive all the way in",
                b.energy_kt,
                b.gap_m * 1e9
            )?,
            Some(b) => writeln!(f, "barrier: {:.4} kT at gap {:.4} nm", b.energy_kt, b.gap_m * 1e9)?,
            None => writeln!(f, "barrier: none")?,
        }
        match ft.secondary_minimum {
            Some(m) => writeln!(f, "secondary minimum: {:.4} kT at gap {:.4} nm", m.energy_kt, m.gap_m * 1e9)?,
            None => writeln!(f, "secondary minimum: none")?,
        }
        writeln!(
            f,
            "Fuchs stability ratio W: {:.6e} (log10 W = {:.4})",
            self.stability_ratio.w,
            self.stability_ratio.ln_w / std::f64::consts::LN_10
        )?;
        write!(
            f,
            "cutoff gap: {:.4} nm (|F| < {:.3e} N beyond it)",
            self.cutoff_gap_m * 1e9,
            self.force_tolerance_n
        )?;
        if let Some(z) = &self.adhesion_zone {
            write!(f, "\n{z:}; barrier {}, W {:.4e}", barrier_summary(&self.features), self.stability_ratio.w)?;
            match &z.plain_dlvo {
                Some((pf, pw)) => write!(f, " (plain DLVO: {}, W {:.4e})", barrier_summary(pf), pw.w)?,
                None => write!(f, " (plain DLVO: none, van der Waals is off)")?,
            }
        }
        Ok(())
    }
}

impl fmt::Display for AdhesionZoneEffect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "JKR zone {}: h_c {:.4} nm, W_adh {:.4e} J/m^2",
            self.zone.name(),
            self.cutoff_gap_m * 1e9,
            self.work_of_adhesion_j_per_m2
        )
    }
}

/// "38.30 kT at 1.812 nm", "27.0 kT at contact (0.165 nm)" or "none".
fn barrier_summary(features: &ProfileFeatures) -> String {
    match features.barrier {
        Some(b) if features.barrier_at_contact => format!("{:.4} kT at contact ({:.4} nm)", b.energy_kt, b.gap_m * 1e9),
        Some(b) => format!("{:.4} kT at {:.4} nm", b.energy_kt, b.gap_m * 1e9),
        None => "none".to_string(),
    }
}
