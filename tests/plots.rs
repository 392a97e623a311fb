//! Plots are written as valid PNG and SVG files with the expected content (not pixels).

use std::path::Path;

use flocdem::plots::study::{FitCurve, ScatterLabels, aggregate_count_vs_time, external_fraction_vs_time, scatter_with_fit, smoluchowski_count};
use flocdem::plots::{Axis, Figure, PlotFiles, Scale, Series};

/// Width and height from decoding the PNG (the whole image, not just the header).
fn decoded_png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature of {}", path.display());
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut pixels).unwrap();
    // A blank image would mean nothing was drawn; white background plus black axes and text.
    let distinct: std::collections::HashSet<&[u8]> = pixels[..frame.buffer_size()].chunks(3).collect();
    assert!(distinct.len() > 2, "{} has {} colours", path.display(), distinct.len());
    (frame.width, frame.height)
}

/// The `<circle>` count and all text of an SVG file, parsed as XML.
fn svg_circles_and_text(path: &Path) -> (usize, String) {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let circles = doc.descendants().filter(|n| n.has_tag_name("circle")).count();
    let words: Vec<&str> = doc.descendants().filter(|n| n.has_tag_name("text")).filter_map(|n| n.text()).collect();
    (circles, words.join("\n"))
}

fn assert_written(files: &PlotFiles, dir: &Path, name: &str) {
    assert_eq!(files.png, dir.join(format!("{name}.png")));
    assert_eq!(files.svg, dir.join(format!("{name}.svg")));
    assert_eq!(decoded_png_size(&files.png), (800, 600));
}

#[test]
fn aggregate_count_plot_has_one_marker_per_time_and_the_prediction_line() {
    let dir = tempfile::tempdir().unwrap();
    let t: Vec<f64> = (0..12).map(|k| 0.5 * k as f64).collect();
    let n: Vec<usize> = t.iter().map(|t| (400.0 / (1.0 + t / 1.5)).round() as usize).collect();
    let t_model: Vec<f64> = (0..100).map(|k| 0.06 * k as f64).collect();
    let n_model = smoluchowski_count(400.0, 1.5, &t_model);
    let files = aggregate_count_vs_time(dir.path(), &t, &n, Some((&t_model, &n_model)), Scale::Linear).unwrap();
    assert_written(&files, dir.path(), "aggregate_count");
    let (circles, text) = svg_circles_and_text(&files.svg);
    // 12 data markers and the data series' legend marker; the prediction is a line, not markers.
    assert_eq!(circles, 12 + 1);
    for label in ["Aggregate count", "time t (s)", "number of aggregates N", "Smoluchowski/Fuchs"] {
        assert!(text.contains(label), "missing {label:?} in SVG text");
    }
    let svg = std::fs::read_to_string(&files.svg).unwrap();
    assert!(svg.contains("<polyline"), "prediction line");
}

#[test]
fn log_log_count_plot_leaves_out_time_zero() {
    let dir = tempfile::tempdir().unwrap();
    let t = [0.0, 1.0, 2.0, 4.0, 8.0];
    let n = [100, 50, 33, 20, 11];
    let files = aggregate_count_vs_time(dir.path(), &t, &n, None, Scale::Log).unwrap();
    let (circles, _) = svg_circles_and_text(&files.svg);
    assert_eq!(circles, 4 + 1, "t = 0 has no place on a log axis");
}

#[test]
fn external_fraction_plot_is_written_in_both_formats() {
    let dir = tempfile::tempdir().unwrap();
    let t: Vec<f64> = (0..30).map(|k| k as f64).collect();
    let fraction: Vec<f64> = t.iter().map(|t| 1.0 - 0.4 * (1.0 - (-t / 10.0f64).exp())).collect();
    let files = external_fraction_vs_time(dir.path(), &t, &fraction).unwrap();
    assert_written(&files, dir.path(), "external_fraction");
    let (circles, text) = svg_circles_and_text(&files.svg);
    assert_eq!(circles, 30 + 1);
    assert!(text.contains("external / primary surface"));
}

#[test]
fn scatter_with_fit_skips_non_finite_points_and_draws_the_curve() {
    let dir = tempfile::tempdir().unwrap();
    let x = [1.0, 1.5, 2.0, f64::NAN, 3.0, 3.5];
    let y = [2.0, 1.6, 1.3, 1.0, f64::INFINITY, 0.9];
    let curve_x = [1.0, 2.0, 3.0, 4.0];
    let curve_y = [2.0, 1.4, 1.0, 0.8];
    let labels = ScatterLabels {
        title: "External surface vs coordination number",
        x: "coordination number C",
        y: "external / primary surface",
        data: "aggregates",
    };
    let curve = FitCurve { label: "power law fit", x: &curve_x, y: &curve_y };
    let files = scatter_with_fit(dir.path(), "external_vs_coordination", labels, &x, &y, Some(curve)).unwrap();
    assert_written(&files, dir.path(), "external_vs_coordination");
    let (circles, text) = svg_circles_and_text(&files.svg);
    assert_eq!(circles, 4 + 1, "the NaN and infinite points are not drawn");
    assert!(text.contains("power law fit") && text.contains("coordination number C"));
}

#[test]
fn a_generic_figure_renders_unlabelled_series_without_a_legend_markup_in_titles_and_a_custom_size() {
    let dir = tempfile::tempdir().unwrap();
    let mut figure = Figure::new("S < 1 & C > 3", Axis::log("x"), Axis::linear("y")).with(Series::points(
        "",
        &[1.0, 10.0, 100.0],
        &[1.0, 2.0, 3.0],
    ));
    figure.size = (640, 480);
    let files = figure.write(&dir.path().join("nested"), "custom").unwrap();
    let (circles, text) = svg_circles_and_text(&files.svg);
    assert_eq!(circles, 3, "no legend marker for an unlabelled series");
    assert!(text.contains("S < 1 & C > 3"), "markup characters escaped and read back");
    assert_eq!(decoded_png_size(&files.png), (640, 480));
}

#[test]
fn an_empty_figure_still_renders() {
    let dir = tempfile::tempdir().unwrap();
    let files = Figure::new("nothing yet", Axis::linear("x"), Axis::log("y")).write(dir.path(), "empty").unwrap();
    assert_eq!(svg_circles_and_text(&files.svg).0, 0);
    decoded_png_size(&files.png);
}

#[test]
fn smoluchowski_count_halves_at_tau() {
    let n = smoluchowski_count(1000.0, 2.0, &[0.0, 2.0, 6.0]);
    assert_eq!(n, vec![1000.0, 500.0, 250.0]);
}

/// (min, max) of x and of y over the points of an SVG `points="x,y x,y ..."` attribute.
fn extent(points: &str) -> ((f64, f64), (f64, f64)) {
    let xy: Vec<(f64, f64)> = points
        .split_whitespace()
        .map(|p| {
            let (x, y) = p.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    let span = |f: fn(&(f64, f64)) -> f64| {
        xy.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)))
    };
    (span(|p| p.0), span(|p| p.1))
}

#[test]
fn an_aggregate_is_drawn_to_scale_with_its_boundaries() {
    use flocdem::plots::aggregate_view::{AggregateView, draw_aggregate};
    // A ring of 8 touching unit discs around a hole, wider along x (centres on an ellipse) so that
    // a distorted aspect ratio would show: every disc must come out as round as it is.
    let centres: Vec<(f64, f64)> = (0..8)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 8.0;
            (3.0 * a.cos(), 2.0 * a.sin())
        })
        .collect();
    let radii = vec![1.0; 8];
    let outer: Vec<(f64, f64)> = (0..90)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 90.0;
            (4.0 * a.cos(), 3.0 * a.sin())
        })
        .collect();
    let pore: Vec<(f64, f64)> = outer.iter().map(|p| (p.0 * 0.4, p.1 * 0.3)).collect();
    let view = AggregateView {
        title: "largest aggregate",
        length_unit: "um",
        centres: &centres,
        radii: &radii,
        external_boundary: &[outer],
        pore_boundaries: &[pore],
    };
    let dir = tempfile::tempdir().unwrap();
    let files = draw_aggregate(dir.path(), "aggregate_0", &view).unwrap();
    let (w, h) = decoded_png_size(&files.png);
    let text = std::fs::read_to_string(&files.svg).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let discs: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("polygon")).collect();
    assert_eq!(discs.len(), 8, "one polygon per particle");
    for disc in &discs {
        let ((x0, x1), (y0, y1)) = extent(disc.attribute("points").unwrap());
        // Pixel rounding of the vertices allows a pixel or two.
        assert!(((x1 - x0) - (y1 - y0)).abs() <= 2.0, "disc {}x{} px: axes not equal", x1 - x0, y1 - y0);
        assert!(x1 - x0 > 40.0, "a unit disc in a ~10-unit frame of 640 px spans ~60 px");
    }
    // Two boundary loops and their two legend lines, told apart from axes and particle outlines by colour.
    let polylines_in = |color: &str| {
        doc.descendants().filter(|n| n.has_tag_name("polyline") && n.attribute("stroke") == Some(color)).count()
    };
    assert_eq!((polylines_in("#D55E00"), polylines_in("#0072B2")), (2, 2), "external and pore loops plus legend");
    assert!(text.contains("external boundary") && text.contains("closed pores") && text.contains("x (um)"));
    assert_eq!((w, h), (752, 762));
}


/// Decoded RGB pixels and width of a PNG held in memory.
fn rgb_pixels(png_bytes: &[u8]) -> (Vec<u8>, usize) {
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut pixels = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut pixels).unwrap();
    assert_eq!(frame.color_type, png::ColorType::Rgb);
    pixels.truncate(frame.buffer_size());
    (pixels, frame.width as usize)
}

/// Unit vector of a colour: its chromaticity, whatever its brightness.
fn direction(c: [f64; 3]) -> [f64; 3] {
    let n = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt().max(1e-9);
    c.map(|v| v / n)
}

/// A 3D aggregate drawn as shaded spheres: not blank, and at the centre of every sphere nothing
/// hides (the nearest in each view), the pixel has the chromaticity of the colour scale at that
/// sphere's external fraction (computed here by the Go-chess code), brighter towards the light
/// than at the far rim; a sphere facing a closed pore is ringed in blue.
#[test]
fn shaded_aggregate_shows_each_sphere_in_the_colour_of_its_external_fraction() {
    use flocdem::analysis::surface::sphere3d::surface_3d;
    use flocdem::plots::colour_scale::external_fraction_colour;
    use flocdem::plots::render::render_png;
    use flocdem::plots::shaded_view::{ShadedAggregate, VIEWS};
    // An L of touching unit spheres: the ends are more exposed than the corner and the middles.
    let centres = vec![[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 2.0]];
    let radii = vec![1.0; centres.len()];
    let s = surface_3d(&centres, &radii, 1.0);
    let own = 4.0 * std::f64::consts::PI;
    let fraction: Vec<f64> = s.per_particle_external.iter().map(|e| e / own).collect();
    assert!(fraction[2] > fraction[0] + 0.1, "{fraction:?}");
    let aggregate = ShadedAggregate {
        title: "L of six spheres".into(),
        centres: centres.clone(),
        radii,
        external_fraction: fraction.clone(),
        closed_pore: vec![false, false, false, false, true, false],
    };
    let (pixels, width) = rgb_pixels(&render_png(&aggregate).unwrap());
    let at = |x: f64, y: f64| -> [f64; 3] {
        let k = 3 * (y.round() as usize * width + x.round() as usize);
        [pixels[k], pixels[k + 1], pixels[k + 2]].map(f64::from)
    };
    let not_white = pixels.chunks(3).filter(|c| c.iter().any(|&v| v < 240)).count();
    assert!(not_white > pixels.len() / 3 / 20, "{not_white} drawn pixels");
    let mut centres_checked = 0;
    for panel in 0..VIEWS.len() {
        let placed = aggregate.placed(panel);
        for (k, s) in placed.iter().enumerate() {
            // Hidden if a sphere drawn later (nearer) covers this centre.
            let covered = placed[k + 1..].iter().any(|t| {
                let d = ((t.centre_px.0 - s.centre_px.0).powi(2) + (t.centre_px.1 - s.centre_px.1).powi(2)).sqrt();
                d < t.radius_px + 2.0
            });
            if covered {
                continue;
            }
            let expected = external_fraction_colour(fraction[s.index]).map(f64::from);
            let seen = at(s.centre_px.0, s.centre_px.1);
            let (a, b) = (direction(seen), direction(expected));
            let distance = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!(distance < 0.03, "panel {panel}, sphere {}: {seen:?} against {expected:?}", s.index);
            // Lit from the upper left: brighter there than at the lower right rim.
            let r = 0.7 * s.radius_px;
            let (lit, dark) = (at(s.centre_px.0 - 0.6 * r, s.centre_px.1 - 0.8 * r), at(s.centre_px.0 + 0.6 * r, s.centre_px.1 + 0.8 * r));
            assert!(lit.iter().sum::<f64>() > dark.iter().sum::<f64>() + 30.0, "{lit:?} vs {dark:?}");
            centres_checked += 1;
            // The pore ring: blue (0, 114, 178) on the sphere's rim, where no other disc is near.
            let alone = |p: (f64, f64)| {
                placed.iter().filter(|t| t.index != s.index).all(|t| ((t.centre_px.0 - p.0).powi(2) + (t.centre_px.1 - p.1).powi(2)).sqrt() > t.radius_px + 4.0)
            };
            let rims = [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)].map(|(dx, dy)| (s.centre_px.0 + dx * s.radius_px, s.centre_px.1 + dy * s.radius_px));
            let Some(&(x, y)) = rims.iter().find(|&&p| alone(p)) else { continue };
            let rim = at(x, y);
            let blue = (rim[0] < 60.0) && (rim[1] - 114.0).abs() < 40.0 && (rim[2] - 178.0).abs() < 40.0;
            assert_eq!(blue, aggregate.closed_pore[s.index], "panel {panel}, sphere {} rim {rim:?}", s.index);
        }
    }
    assert!(centres_checked >= 10, "{centres_checked}");
}

/// Issue 16: the aggregate count's log axis drew the label 100 twice (plotters' log key points
/// add 9 x 10^k + 10^k beside the bold 10^(k+1)). Every range from a tenth of a decade to nine
/// decades, at both ends of a decade, must give distinct, increasing labels inside the range,
/// at least two of them, and no grid value twice.
#[test]
fn log_axis_tick_labels_are_distinct_increasing_and_inside_the_range() {
    use flocdem::plots::figure::{log_tick_labels, log_ticks};
    let mut ranges = vec![(0.8, 300.0), (1.0, 100.0), (0.5, 120.0), (90.0, 110.0), (3e-7, 2e-3)];
    for lo_exp in [-3.0, -0.3, 0.0, 0.95, 2.0] {
        for decades in [0.1, 0.3, 0.7, 1.0, 1.5, 2.0, 3.0, 6.0, 9.0] {
            let lo: f64 = 10f64.powf(lo_exp);
            ranges.push((lo, lo * 10f64.powf(decades)));
        }
    }
    for (lo, hi) in ranges {
        let ticks = log_ticks(lo, hi);
        let labels = log_tick_labels(lo, hi);
        let unique: std::collections::HashSet<&String> = labels.iter().collect();
        assert_eq!(unique.len(), labels.len(), "{lo}..{hi}: labels {labels:?}");
        assert!(labels.len() >= 2, "{lo}..{hi}: labels {labels:?}");
        assert!(ticks.labelled.windows(2).all(|w| w[0] < w[1]), "{lo}..{hi}: {ticks:?}");
        assert!(ticks.labelled.iter().all(|&v| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9)), "{lo}..{hi}: {ticks:?}");
        let mut all: Vec<f64> = ticks.labelled.iter().chain(&ticks.unlabelled).copied().collect();
        all.sort_by(f64::total_cmp);
        assert!(all.windows(2).all(|w| w[1] > w[0] * (1.0 + 1e-9)), "{lo}..{hi}: a grid value twice in {all:?}");
    }
}
