//! The end of a run: the Smoluchowski/Fuchs reference of its scene, the final metrics for
//! `summary.json`, the plots in `DIR/plots/`, and `fit.json` from its own `aggregates.csv`.

use std::path::Path;

use crate::theory::kinetics::{coagulation_time, constant_kernel_count, fast_coagulation_kernel, fit_constant_kernel_tau};
use crate::analysis::aggregates::Aggregate;
use crate::analysis::population::{Population, PopulationTotals, primary_surface};
use crate::plots::report_page::{ReportPage, ViewedAggregate, flatten_json};
use crate::plots::shaded_view::{ShadedAggregate, draw_shaded};
use crate::simulation::fit::{FitArgs, FitInput, FitRowReader, fit_input_report, plot_against_structure, plot_fit_vs_data, structure_plots};
use crate::simulation::trend::{AggregatesTable, RowCounts, RunTrend, TrendColumns, TrendRow, TrendRowReader, TrendRows};
use crate::error::Result;
use crate::theory::dlvo::dlvo_report;
use crate::files::write_atomically;
use crate::plots::render::PlotFiles;
use crate::plots::run_figures::{self, CountCurve};
use crate::scene::ResolvedScene;
use crate::scene::interactions::pair_index;
use crate::geom::Dim;

/// Fuchs W and the Smoluchowski time they give: for one species, its W with itself; for a
/// mixture, the effective W of the initial mean kernel over every species pair.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CoagulationReference {
    /// One species: its W. A mixture: k_fast / K_mean, K_mean = sum_ij x_i x_j k_ij the initial
    /// mean kernel (x_i the number fractions, k_ij = k_fast (a_i + a_j)^2 / (4 a_i a_j) / W_ij the
    /// Brownian kernel of unequal spheres over the pair's W, nominal radii).
    pub stability_ratio: f64,
    pub ln_stability_ratio: f64,
    /// Fast kernel 8 k_B T / (3 mu), m^3/s.
    pub fast_kernel_m3_per_s: f64,
    /// Number density used, m^-3.
    pub number_density_per_m3: f64,
    /// tau = 2 W / (K n0), s.
    pub coagulation_time_s: f64,
    /// How n0 was taken, and whether the curve is a prediction or a guide.
    pub basis: String,
    /// A mixture's W per species pair (empty for one species).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub pairs: Vec<PairStability>,
}

/// One species pair's Fuchs W (nominal radii), in a mixture's [`CoagulationReference`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PairStability {
    pub species_i: String,
    pub species_j: String,
    pub stability_ratio: f64,
}

/// Fuchs W and tau of a resolved scene; `None` without `[interactions]` (particles then never
/// stick, so no coagulation law applies) or when a pair law cannot be resolved. A mixture's tau is
/// that of its initial mean kernel ([`CoagulationReference::stability_ratio`]): the initial rate
/// of a constant-kernel law, a guide once aggregates of different make-up form (cells repelling
/// cells and collected by clay: the count falls fast while clay is free, slowly after).
pub fn coagulation_reference(scene: &ResolvedScene) -> Option<CoagulationReference> {
    scene.interactions.as_ref()?;
    let (chemistry, interactions) = scene.surface_interactions().ok()?;
    let interactions = interactions?;
    let species = scene.species_radii();
    let counts: Vec<f64> = scene.species.iter().map(|s| s.count.unwrap_or(0) as f64).collect();
    let n: f64 = counts.iter().sum();
    let pair_w = |a: usize, b: usize| -> Option<(f64, f64)> {
        let (si, sj) = (&species[a], &species[b]);
        let context = chemistry.pair_context(&si.name, &sj.name);
        let law = &interactions.pairs[pair_index(a, b, species.len())].law;
        let report = dlvo_report(law, si.radius_m, sj.radius_m, chemistry.temperature_k, interactions.force_tolerance_n, context).ok()?;
        Some((report.stability_ratio.w, report.stability_ratio.ln_w))
    };
    let kernel = fast_coagulation_kernel(scene.fluid.temperature, scene.fluid.viscosity);
    let (w, ln_w, pairs) = if species.len() == 1 {
        let (w, ln_w) = pair_w(0, 0)?;
        (w, ln_w, Vec::new())
    } else {
        let mut mean = 0.0;
        let mut pairs = Vec::new();
        for a in 0..species.len() {
            for b in a..species.len() {
                let (w_ab, _) = pair_w(a, b)?;
                let (ra, rb) = (species[a].radius_m, species[b].radius_m);
                let k_ab = kernel * (ra + rb).powi(2) / (4.0 * ra * rb) / w_ab;
                // Ordered pairs: a != b counts twice.
                let weight = if a == b { 1.0 } else { 2.0 } * counts[a] * counts[b] / (n * n);
                mean += weight * k_ab;
                pairs.push(PairStability { species_i: species[a].name.clone(), species_j: species[b].name.clone(), stability_ratio: w_ab });
            }
        }
        (kernel / mean, (kernel / mean).ln(), pairs)
    };
    let s = species.first()?;
    let measure = scene.domain.measure();
    let (density, basis) = if scene.is_planar() {
        (
            n / measure / (2.0 * s.radius_m),
            "planar: the 3D formula at n0 = n_A/(2a) (area density over a slab one diameter thick), a rough guide: the 2D kernel is not constant".to_string(),
        )
    } else if pairs.is_empty() {
        (n / measure, "3D: n0 = N/V, equal spheres, Brownian (perikinetic) coagulation".to_string())
    } else {
        (
            n / measure,
            "3D: n0 = N/V, a mixture: the initial mean Brownian kernel over its species pairs (nominal radii, each pair's W into the primary minimum), a constant-kernel guide without differential sedimentation or pairs held in secondary minima".to_string(),
        )
    };
    Some(CoagulationReference {
        stability_ratio: w,
        ln_stability_ratio: ln_w,
        fast_kernel_m3_per_s: kernel,
        number_density_per_m3: density,
        coagulation_time_s: coagulation_time(kernel, w, density),
        basis,
        pairs,
    })
}

/// The last analysis, for `summary.json` and sweep tables.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FinalMetrics {
    pub t_s: f64,
    pub n_aggregates: usize,
    pub mean_aggregate_size: f64,
    pub largest_aggregate_size: usize,
    pub mean_coordination_number: f64,
    pub fractal_dimension: Option<f64>,
    pub fractal_dimension_se: Option<f64>,
    pub total_surface_fraction: Option<f64>,
    pub external_surface_fraction: Option<f64>,
    pub closed_pore_surface_fraction: Option<f64>,
    pub n_closed_pores: Option<usize>,
}

impl FinalMetrics {
    pub fn new(t_s: f64, t: &PopulationTotals) -> Self {
        FinalMetrics {
            t_s,
            n_aggregates: t.n_aggregates,
            mean_aggregate_size: t.mean_size,
            largest_aggregate_size: t.largest_size,
            mean_coordination_number: t.mean_coordination_number,
            fractal_dimension: t.mass_radius.map(|f| f.fractal_dimension),
            fractal_dimension_se: t.mass_radius.map(|f| f.fractal_dimension_se),
            total_surface_fraction: t.fraction(t.total_surface),
            external_surface_fraction: t.fraction(t.external_surface),
            closed_pore_surface_fraction: t.fraction(t.closed_pore_surface),
            n_closed_pores: t.n_closed_pores,
        }
    }
}

/// What the end of a run wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Ending {
    /// "fit.json (best form ...)", or why no fit was written.
    pub fit: String,
    /// Plot files, relative to the run folder.
    pub plots: Vec<String>,
    /// S against C and D_f over the run's aggregates.
    pub trend: RunTrend,
}

/// Largest final aggregates drawn (and shown in the report's 3D view).
const DRAWN_AGGREGATES: usize = 3;

/// The `count` largest aggregates of `population` with two or more particles, largest first
/// (ties by label), for the report's 3D view; empty when the surface was not measured.
pub fn viewed_aggregates(population: &Population, count: usize) -> Vec<ViewedAggregate> {
    let Some(surfaces) = &population.particle_surfaces else { return Vec::new() };
    let mut order: Vec<&Aggregate> = population.labelled.aggregates.iter().filter(|a| a.len() >= 2).collect();
    order.sort_by(|a, b| b.len().cmp(&a.len()).then(a.label.cmp(&b.label)));
    order
        .into_iter()
        .take(count)
        .map(|a| {
            let centres: Vec<[f64; 3]> = a.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
            let pick = |values: &[f64]| -> Vec<f64> { a.members.iter().map(|&i| values[i]).collect() };
            let primary: Vec<f64> = a.radii.iter().map(|&r| primary_surface(population.dim, r)).collect();
            ViewedAggregate::new(a.label, &centres, &a.radii, &pick(&surfaces.external), &pick(&surfaces.closed_pore), &primary)
        })
        .collect()
}

/// Keys of summary.json the report leaves out: the plots (shown instead), and the wall time and
/// its rate, so that the same scene and seed give the same report byte for byte.
const NOT_IN_REPORT: [&str; 3] = ["plots", "wall_time_s", "us_per_particle_step"];

/// Rows of the run's summary table the report leaves out: the wall time, and paths that depend
/// on where the run was written.
const HEADLINES_NOT_IN_REPORT: [&str; 3] = ["wall time", "outputs", "report"];

/// Writes `out/report.html`: `headline` (the run's summary table) and `summary` (summary.json's
/// content, folded) as tables, the PNG plots among `plots` (relative to `out`), and the 3D view
/// of the largest final aggregates.
pub fn write_report(
    out: &Path,
    headline: &[(&str, String)],
    summary: &serde_json::Value,
    plots: &[String],
    last: Option<&Population>,
) -> Result<()> {
    let scene = summary["scene"].as_str().unwrap_or("run");
    let page = ReportPage {
        title: format!("flocdem run: {scene}"),
        summary: headline
            .iter()
            .filter(|(k, _)| !HEADLINES_NOT_IN_REPORT.contains(k))
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect(),
        details: flatten_json(summary).into_iter().filter(|(k, _)| !NOT_IN_REPORT.contains(&k.as_str())).collect(),
        points: None,
        plots: plots.iter().filter(|p| p.ends_with(".png")).map(|p| out.join(p)).collect(),
        aggregates: last.map(|p| viewed_aggregates(p, DRAWN_AGGREGATES)).unwrap_or_default(),
    };
    page.write(&out.join("report.html"))
}

/// An aggregates table read once for both its trend and its fit: the trend's rows and counts
/// (its errors are the table's: a missing column, a bad cell), and the fit's rows or why they
/// could not be read (a column only the fit needs; a cell only the fit reads), which a run
/// reports instead of a fit.
pub fn read_trend_and_fit(path: &Path, selection: TrendRows, args: &FitArgs) -> Result<((Vec<TrendRow>, RowCounts), Result<FitInput>)> {
    let table = AggregatesTable::open(path)?;
    let mut trend = TrendRowReader::new(path, selection, &table.headers)?;
    let mut fit = FitRowReader::new(path, args, &table.headers);
    table.for_each(|record| {
        trend.push(record)?;
        if let Ok(rows) = &mut fit
            && let Err(e) = rows.push(record)
        {
            fit = Err(e);
        }
        Ok(())
    })?;
    Ok((trend.finish(), fit.map(FitRowReader::finish)))
}

/// Draws the plots and writes `fit.json` into `out`.
pub fn finish(
    out: &Path,
    dim: Dim,
    history: &[(f64, PopulationTotals)],
    last: Option<&Population>,
    probe_radius: f64,
    coagulation: Option<&CoagulationReference>,
) -> Result<Ending> {
    let dir = out.join("plots");
    let mut files: Vec<PlotFiles> = Vec::new();
    let t: Vec<f64> = history.iter().map(|h| h.0).collect();
    let counts: Vec<f64> = history.iter().map(|h| h.1.n_aggregates as f64).collect();
    if let (Some(&n0), Some(&t_end)) = (counts.first(), t.last()) {
        let grid: Vec<f64> = (0..=200).map(|k| t_end * k as f64 / 200.0).collect();
        let mut curves = Vec::new();
        if let Some(c) = coagulation {
            let label = if dim == Dim::Two {
                format!("3D Smoluchowski/Fuchs at n = n_A/2a (rough guide), W = {:.3}, tau = {:.3} s", c.stability_ratio, c.coagulation_time_s)
            } else if c.pairs.is_empty() {
                format!("Smoluchowski/Fuchs N0/(1+t/tau), W = {:.3}, tau = {:.3} s", c.stability_ratio, c.coagulation_time_s)
            } else {
                format!("Brownian Smoluchowski N0/(1+t/tau), the mixture's initial mean kernel (W {:.3}), tau = {:.3} s", c.stability_ratio, c.coagulation_time_s)
            };
            curves.push(CountCurve { label, count: constant_kernel_count(n0, c.coagulation_time_s, &grid), t_s: grid.clone() });
        }
        if let Some(tau) = fit_constant_kernel_tau(&t, &counts) {
            curves.push(CountCurve {
                label: format!("constant-kernel law fitted to this run, tau = {tau:.3} s"),
                count: constant_kernel_count(n0, tau, &grid),
                t_s: grid,
            });
        }
        files.push(run_figures::aggregate_count(&dir, &t, &counts, &curves)?);
    }
    let fractions = |f: fn(&PopulationTotals) -> Option<f64>| -> Option<Vec<f64>> {
        history.iter().map(|h| h.1.fraction(f(&h.1))).collect()
    };
    if let (Some(e), Some(c), Some(s)) =
        (fractions(|t| t.external_surface), fractions(|t| t.closed_pore_surface), fractions(|t| t.total_surface))
        && !history.is_empty()
    {
        let measure = if dim == Dim::Two { "perimeter" } else { "area" };
        files.push(run_figures::surface_fractions(&dir, &t, &e, &c, &s, measure)?);
    }
    if let Some(p) = last {
        let multi: Vec<_> = p.labelled.aggregates.iter().filter(|a| a.len() >= 2).cloned().collect();
        files.extend(run_figures::largest_aggregates(&dir, dim, &multi, probe_radius, DRAWN_AGGREGATES)?);
        if dim == Dim::Three {
            for (k, v) in viewed_aggregates(p, DRAWN_AGGREGATES).iter().enumerate() {
                let title = format!("Aggregate {} ({} particles), um; colour: external fraction", v.label, v.radii_um.len());
                files.push(draw_shaded(&dir, &format!("largest_aggregate_{}_3d", k + 1), &ShadedAggregate::from_viewed(title, v))?);
            }
        }
    }
    let fit_args = FitArgs {
        aggregates: out.join("aggregates.csv"),
        output: None,
        plot: None,
        primary_radius: None,
        dim: dim.count() as u8,
        min_particles: 1,
        final_only: false,
    };
    let ((rows, counts), fit_input) = read_trend_and_fit(&fit_args.aggregates, TrendRows::EveryAnalysis, &fit_args)?;
    let columns = TrendColumns::of(&rows);
    let trend = RunTrend::from_columns(&columns, counts);
    let c_data = format!("aggregates >= {} particles, every analysis time", trend.min_particles);
    let d_data = format!("aggregates with a D_f (>= {} particles), every analysis time", trend.min_particles_fractal_dimension);
    let structure = structure_plots(&columns, &trend, [&c_data, &d_data]);
    // The fit's rows read once: their counts explain a fit that cannot be made.
    let fitted = match fit_input {
        Ok(input) if input.rows.used < 4 => Err(format!(
            "not written: {} of {} aggregate rows usable ({} without a fractal dimension: fewer than {} particles or too compact a span); the fit needs at least 4",
            input.rows.used,
            input.rows.read,
            input.rows.skipped_empty,
            crate::analysis::fractal::MIN_PARTICLES_FOR_DIMENSION
        )),
        Ok(input) => fit_input_report(&fit_args, input).map_err(|e| format!("not written: {e}")),
        Err(e) => Err(format!("not written: {e}")),
    };
    let fit = match fitted {
        Ok((report, observations, best)) => {
            let json = serde_json::to_string_pretty(&report).expect("the fit serializes");
            write_atomically(&out.join("fit.json"), format!("{json}\n").as_bytes())?;
            files.push(plot_fit_vs_data(&dir, &observations, &best)?);
            files.extend(plot_against_structure(&dir, &structure, Some((&observations, &best)))?);
            format!("fit.json (best form {}, {} rows)", report.best_model, report.rows.used)
        }
        Err(reason) => {
            // Draw what there is, without a curve.
            if !columns.c.is_empty() {
                files.extend(plot_against_structure(&dir, &structure, None)?);
            }
            reason
        }
    };
    let relative = |p: &Path| p.strip_prefix(out).unwrap_or(p).display().to_string();
    let plots = files.iter().flat_map(|f| [relative(&f.png), relative(&f.svg)]).collect();
    Ok(Ending { fit, plots, trend })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mixtures_reference_is_its_initial_mean_kernel_over_the_species_pairs() {
        // 300 cells (0.5 um, -18 mV) and 100 clay particles (1 um, +20 mV) at 10 mM: cells repel
        // cells and clay clay (W ~1e13 and more), cells and clay attract. The initial rate is
        // -dN/dt = (1/2) sum_ij k_ij n_i n_j, k_ij = (2 k_B T / 3 mu) (a_i + a_j)^2 / (a_i a_j) / W_ij,
        // written out here by ordered pairs; tau = 2 / (K_mean n0) with K_mean its mean kernel.
        let text = "[[species]]\nname = \"cells\"\ncount = 300\nradius = 0.5e-6\ndensity = 1050.0\n\
                    [[species]]\nname = \"clay\"\ncount = 100\nradius = 1e-6\ndensity = 2650.0\n\
                    [domain]\nboundary = \"periodic\"\nsize = [4e-5, 4e-5, 4e-5]\n\
                    [chemistry]\nionic_strength_mol_per_l = 0.01\n[chemistry.species.cells]\nzeta = -0.018\n[chemistry.species.clay]\nzeta = 0.020\n\
                    [interactions]\n[run]\nduration = 1.0\nseed = 1\n";
        let file = Path::new("mixture.toml");
        let scene = crate::scene::Scene::parse(text, file).unwrap().resolve(file).unwrap();
        let c = coagulation_reference(&scene).expect("a reference");
        assert_eq!(c.pairs.len(), 3);
        let w = |a: &str, b: &str| c.pairs.iter().find(|p| p.species_i == a && p.species_j == b).unwrap().stability_ratio;
        assert!(w("cells", "cells") > 1e10 && w("clay", "clay") > 1e10 && w("cells", "clay") < 2.0, "{:?}", c.pairs);
        let (t, mu) = (scene.fluid.temperature, scene.fluid.viscosity);
        let k = |ra: f64, rb: f64, w: f64| 2.0 * crate::constants::BOLTZMANN * t / (3.0 * mu) * (ra + rb).powi(2) / (ra * rb) / w;
        let (n_cells, n_clay, volume) = (300.0, 100.0, 6.4e-14);
        let rate = 0.5
            * (k(0.5e-6, 0.5e-6, w("cells", "cells")) * n_cells * n_cells
                + 2.0 * k(0.5e-6, 1e-6, w("cells", "clay")) * n_cells * n_clay
                + k(1e-6, 1e-6, w("clay", "clay")) * n_clay * n_clay)
            / (volume * volume);
        let n0 = 400.0 / volume;
        // N0 / (1 + t / tau) falls at N0 / tau at t = 0, per unit volume n0 / tau.
        let tau = n0 / rate;
        assert!((c.coagulation_time_s / tau - 1.0).abs() < 1e-12, "{} against {tau}", c.coagulation_time_s);
        assert!((c.number_density_per_m3 / n0 - 1.0).abs() < 1e-12);
        assert!(c.basis.contains("mixture"), "{}", c.basis);
    }

    /// A run folder whose aggregates.csv holds `rows` (t_s, label, n_particles, C, D_f, external, primary).
    fn run_folder(rows: &[&str]) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        let mut text = String::from("t_s,label,n_particles,coordination_number,fractal_dimension,external_surface,primary_surface\n");
        for r in rows {
            text.push_str(r);
            text.push('\n');
        }
        std::fs::write(dir.path().join("aggregates.csv"), text).unwrap();
        dir
    }

    #[test]
    fn a_fit_with_too_few_rows_says_how_many_it_had_and_writes_no_fit_json() {
        let dir = run_folder(&["1,0,40,2.1,1.5,10,40", "1,1,45,2.2,1.6,11,45", "1,2,12,1.9,,4,12", "1,3,3,1.3,,3,3"]);
        let ending = finish(dir.path(), Dim::Two, &[], None, 0.5e-6, None).unwrap();
        assert_eq!(
            ending.fit,
            "not written: 2 of 4 aggregate rows usable (2 without a fractal dimension: fewer than 30 particles or too compact a span); the fit needs at least 4"
        );
        assert!(!dir.path().join("fit.json").exists());
        // The structure plots are drawn without a curve.
        assert!(ending.plots.iter().any(|p| p == "plots/external_vs_coordination.png"), "{:?}", ending.plots);
    }

    #[test]
    fn one_read_gives_what_the_trend_and_the_fit_read_alone_and_keeps_the_trend_when_the_fit_fails() {
        let dir = run_folder(&["1,0,40,2.1,1.5,10,40", "1,1,12,1.9,,4,12", "2,0,45,2.2,1.6,11,45", "2,1,12,1.9,,4,12"]);
        let path = dir.path().join("aggregates.csv");
        let args = FitArgs { aggregates: path.clone(), output: None, plot: None, primary_radius: None, dim: 2, min_particles: 1, final_only: false };
        let (trend, fit) = read_trend_and_fit(&path, TrendRows::EveryAnalysis, &args).unwrap();
        assert_eq!(trend, crate::simulation::trend::read_trend_rows(&path, TrendRows::EveryAnalysis).unwrap());
        assert_eq!(fit.unwrap(), crate::simulation::fit::read_fit_input(&path, &args).unwrap());
        // A time the trend only compares as text but the fit must read as a number.
        let bad = run_folder(&["1,0,40,2.1,1.5,10,40", "late,1,45,2.2,1.6,11,45"]);
        let path = bad.path().join("aggregates.csv");
        let (trend, fit) = read_trend_and_fit(&path, TrendRows::EveryAnalysis, &FitArgs { aggregates: path.clone(), ..args }).unwrap();
        assert_eq!((trend.0.len(), trend.1.analysis_times), (2, 2));
        let err = fit.unwrap_err().to_string();
        assert!(err.contains("line 3, column 't_s': 'late' is not a finite number"), "{err}");
    }
}
