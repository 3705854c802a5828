//! PNG figures of an experiment's [`Report`]: its series as lines with shaded 95 % CI
//! bands, or as points with CI error bars, with axes, labels, title and a legend that
//! draws every line as the plot draws it and says what the shading means.
//!
//! Text needs a font, and a fresh machine may have none installed, so the DejaVu Sans
//! font is embedded in the binary (the `dejavu` crate ships its bytes) and handed to
//! plotters' ab_glyph renderer: no system fonts, no fontconfig.

use std::ops::Range;
use std::path::Path;
use std::sync::Once;

use anyhow::Context as _;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use ant_sim::experiments::report::{Axis, Corner, Figure, FigureStyle, Report, Series, fmt_num};

use crate::output_file::OutputFile;

/// Figure size in pixels.
pub const SIZE: (u32, u32) = (1000, 640);

/// Series colours (colour-blind-safe Okabe–Ito palette), in series order.
const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

static FONTS: Once = Once::new();

fn register_fonts() {
    FONTS.call_once(|| {
        // The embedded bytes are a valid TrueType font; if plotters ever refused them the
        // figure would fail with a drawing error below, not here.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// Draws the figure of `report` into the PNG file `path`.
pub fn draw(report: &Report, path: &Path) -> anyhow::Result<()> {
    register_fonts();
    let file =
        OutputFile::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    draw_png(report, file.tmp_path())
        .map_err(|e| anyhow::anyhow!("{e}"))
        .with_context(|| format!("cannot draw {}", path.display()))?;
    file.commit()
        .with_context(|| format!("cannot write {}", path.display()))
}

/// An axis tick label: whole numbers without decimals.
fn tick(v: f64) -> String {
    if v == v.round() && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        fmt_num(v)
    }
}

/// Whether every x of every series is a whole number.
fn whole_xs(report: &Report) -> bool {
    report
        .series
        .iter()
        .flat_map(|s| &s.points)
        .all(|p| p.x.fract() == 0.0)
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// `(x, mean, low, high)` of the points that have a mean. On a log axis a mean must be
/// positive, and a CI reaching down to zero or below (few trials) is cut at a tenth of
/// the mean: plotters' log axis cannot place ticks below zero (it loops forever).
/// On a linear axis, a series whose means are all non-negative (times, shares) has its
/// band cut at zero: a t interval of two trials can reach below it, the quantity cannot.
fn finite_points(s: &Series, log_y: bool) -> impl Iterator<Item = (f64, f64, f64, f64)> + '_ {
    let non_negative = s.points.iter().all(|p| p.mean.is_nan() || p.mean >= 0.0);
    s.points
        .iter()
        .filter(move |p| p.n > 0 && p.mean.is_finite() && (!log_y || p.mean > 0.0))
        .map(move |p| {
            let lo = if !p.ci95[0].is_finite() {
                p.mean
            } else if log_y && p.ci95[0] < 0.1 * p.mean {
                0.1 * p.mean
            } else if non_negative && p.ci95[0] < 0.0 {
                0.0
            } else {
                p.ci95[0]
            };
            let hi = if p.ci95[1].is_finite() {
                p.ci95[1]
            } else {
                p.mean
            };
            (p.x, p.mean, lo, hi)
        })
}

fn draw_png(report: &Report, path: &Path) -> DrawResult {
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let fig = &report.figure;
    let pts: Vec<(f64, f64, f64, f64)> = report
        .series
        .iter()
        .flat_map(|s| finite_points(s, fig.log_y))
        .collect();
    let (mut x0, mut x1) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (mut y0, mut y1) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.2), b.max(p.3))
        });
    if pts.is_empty() {
        (x0, x1, y0, y1) = (0.0, 1.0, 1.0, 10.0);
    }
    // Reference lines must be inside the plot.
    for r in &fig.references {
        match r.axis {
            Axis::X => (x0, x1) = (x0.min(r.at), x1.max(r.at)),
            Axis::Y if !fig.log_y || r.at > 0.0 => (y0, y1) = (y0.min(r.at), y1.max(r.at)),
            Axis::Y => {}
        }
    }
    if fig.style == FigureStyle::ErrorBars {
        (x0, x1) = (x0 - 0.5, x1 + 0.5);
    } else if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if fig.log_y {
        // Every point is positive here; guard the empty plot all the same.
        let lo = if y0 > 0.0 && y0.is_finite() { y0 } else { 1.0 };
        let y = (lo / 1.3, y1 * 1.3);
        let ticks = log_ticks(y.0, y.1);
        render(
            &root,
            report,
            x0..x1,
            y,
            (y.0..y.1).log_scale().with_key_points(ticks),
        )?;
    } else {
        // Linear axes of non-negative quantities (times, percentages) start at zero.
        let lo = if y0 >= 0.0 { 0.0 } else { y0 };
        let y = (lo, y1 + 0.1 * (y1 - lo).max(1e-9));
        render(&root, report, x0..x1, y, y.0..y.1)?;
    }
    root.present()?;
    Ok(())
}

/// Tick values 1, 2 and 5 times each power of ten inside `lo..=hi`: plotters' own log
/// axis labels only powers of ten, which leaves a curve within one decade (the saturation
/// run's 15 000-40 000 s) with a single label or none.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let (first, last) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    (first..=last)
        .flat_map(|k| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(k)))
        .filter(|v| (lo..=hi).contains(v))
        .collect()
}

fn render<Y>(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    report: &Report,
    x: Range<f64>,
    (y_lo, y_hi): (f64, f64),
    y: Y,
) -> DrawResult
where
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let fig = &report.figure;
    let mut chart = ChartBuilder::on(root)
        .caption(
            &report.title,
            ("sans-serif", 26).into_font().style(FontStyle::Bold),
        )
        .margin(20)
        .x_label_area_size(55)
        .y_label_area_size(90)
        .build_cartesian_2d(x.clone(), y)?;
    let x_fmt = |v: &f64| tick(*v);
    let y_fmt = |v: &f64| tick(*v);
    let y_desc = if fig.log_y {
        format!("{}, log scale", fig.y_label)
    } else {
        fig.y_label.clone()
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(fig.x_label.as_str())
        .y_desc(y_desc)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 19))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .light_line_style(RGBColor(235, 235, 235));
    if fig.log_y {
        // plotters draws many light lines per decade on a log axis; they crowd into a
        // grey band near each power of ten.
        mesh.y_max_light_lines(1);
    }
    if fig.style == FigureStyle::ErrorBars {
        let n = (x.end - x.start).round() as usize;
        mesh.x_labels(n.max(1)).disable_x_mesh();
    } else if x.end - x.start <= 20.0 && whole_xs(report) {
        // A few whole x values (coverage indices): one label each, no 1.5.
        mesh.x_labels((x.end - x.start).round() as usize + 1);
    }
    mesh.draw()?;

    let count = report.series.len().max(1) as f64;
    for (i, s) in report.series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let pts: Vec<_> = finite_points(s, fig.log_y).collect();
        match fig.style {
            FigureStyle::Bands => draw_band(&mut chart, s, color, &pts)?,
            FigureStyle::ErrorBars => {
                // Series side by side around each x so that their bars do not overlap.
                let dx = 0.22 * (i as f64 - (count - 1.0) / 2.0);
                draw_error_bars(&mut chart, s, color, &pts, dx)?;
            }
        }
    }
    if !report.series.is_empty() {
        draw_ci_key(&mut chart, fig.style)?;
    }
    draw_references(&mut chart, fig, &x, (y_lo, y_hi))?;
    draw_legend(&mut chart, fig.legend)
}

/// A chart with a linear x axis and the y axis `Y` (linear or logarithmic).
type Chart<'a, 'b, Y> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, Y>>;

/// A series' means as a line over its shaded 95 % CI band; a lone point as a dot with its
/// CI as a bar, since a line through one point draws nothing.
fn draw_band<'a, 'b: 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'a, 'b, Y>,
    s: &Series,
    color: RGBColor,
    pts: &[(f64, f64, f64, f64)],
) -> DrawResult {
    let band: Vec<(f64, f64)> = pts
        .iter()
        .map(|p| (p.0, p.3))
        .chain(pts.iter().rev().map(|p| (p.0, p.2)))
        .collect();
    chart.draw_series(std::iter::once(Polygon::new(
        band,
        color.mix(0.22).filled(),
    )))?;
    chart
        .draw_series(LineSeries::new(
            pts.iter().map(|p| (p.0, p.1)),
            color.stroke_width(2),
        ))?
        .label(s.name.as_str())
        .legend(move |(lx, ly)| {
            PathElement::new(vec![(lx, ly), (lx + 24, ly)], color.stroke_width(3))
        });
    // A line through one point draws nothing (the saturation figure's
    // unfinished coverage): mark it, with its CI as a bar.
    if let [p] = pts {
        chart.draw_series(std::iter::once(Circle::new((p.0, p.1), 5, color.filled())))?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(p.0, p.2), (p.0, p.3)],
            color.stroke_width(2),
        )))?;
    }
    Ok(())
}

/// A series' means as dots with 95 % CI error bars, shifted by `dx` along x, joined by a
/// faint line.
fn draw_error_bars<'a, 'b: 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'a, 'b, Y>,
    s: &Series,
    color: RGBColor,
    pts: &[(f64, f64, f64, f64)],
    dx: f64,
) -> DrawResult {
    let at = |p: &(f64, f64, f64, f64)| p.0 + dx;
    chart.draw_series(LineSeries::new(
        pts.iter().map(|p| (at(p), p.1)),
        color.mix(0.5).stroke_width(1),
    ))?;
    chart.draw_series(
        pts.iter()
            .map(|p| PathElement::new(vec![(at(p), p.2), (at(p), p.3)], color.stroke_width(2))),
    )?;
    for end in [2usize, 3] {
        chart.draw_series(pts.iter().map(|p| {
            let v = if end == 2 { p.2 } else { p.3 };
            PathElement::new(
                vec![(at(p) - 0.05, v), (at(p) + 0.05, v)],
                color.stroke_width(2),
            )
        }))?;
    }
    chart
        .draw_series(
            pts.iter()
                .map(|p| Circle::new((at(p), p.1), 5, color.filled())),
        )?
        .label(s.name.as_str())
        .legend(move |(lx, ly)| Circle::new((lx + 12, ly), 5, color.filled()));
    Ok(())
}

/// What the shading (or the bars) means, as a legend entry of its own.
fn draw_ci_key<'a, 'b: 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'a, 'b, Y>,
    style: FigureStyle,
) -> DrawResult {
    let grey = RGBColor(120, 120, 120);
    let (label, bars) = match style {
        FigureStyle::Bands => ("shaded: 95 % CI of the mean", false),
        FigureStyle::ErrorBars => ("bars: 95 % CI of the mean", true),
    };
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
        .label(label)
        .legend(
            move |(lx, ly)| -> DynElement<'static, BitMapBackend<'_>, (i32, i32)> {
                if bars {
                    PathElement::new(
                        vec![(lx + 12, ly - 7), (lx + 12, ly + 7)],
                        grey.stroke_width(2),
                    )
                    .into_dyn()
                } else {
                    Rectangle::new([(lx, ly - 6), (lx + 24, ly + 6)], grey.mix(0.22).filled())
                        .into_dyn()
                }
            },
        );
    Ok(())
}

/// The figure's reference lines across the plot (`x` wide, `y_lo..y_hi` high), dashed.
fn draw_references<'a, 'b: 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'a, 'b, Y>,
    fig: &Figure,
    x: &Range<f64>,
    (y_lo, y_hi): (f64, f64),
) -> DrawResult {
    for (i, r) in fig.references.iter().enumerate() {
        let line = match r.axis {
            Axis::X => vec![(r.at, y_lo), (r.at, y_hi)],
            Axis::Y => vec![(x.start, r.at), (x.end, r.at)],
        };
        // Alternate long grey dashes and short black ones, so that two references at
        // nearby heights stay apart; the legend draws each with its own pattern.
        let (style, dash, gap) = if i % 2 == 0 {
            (RGBColor(90, 90, 90), 8, 6)
        } else {
            (BLACK, 3, 4)
        };
        chart
            .draw_series(DashedLineSeries::new(
                line,
                dash,
                gap,
                style.stroke_width(2),
            ))?
            .label(r.label.as_str())
            .legend(move |(lx, ly)| {
                DashedPathElement::new(
                    vec![(lx, ly), (lx + 30, ly)],
                    dash,
                    gap,
                    style.stroke_width(2),
                )
            });
    }
    Ok(())
}

/// The legend box in the figure's corner.
fn draw_legend<'a, 'b: 'a, Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'a, 'b, Y>,
    corner: Corner,
) -> DrawResult {
    chart
        .configure_series_labels()
        .position(match corner {
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
        })
        .label_font(("sans-serif", 17))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use ant_sim::experiments::EXPERIMENTS;
    use ant_sim::experiments::report::{Figure, Point, Reference, Settings};

    use super::*;

    #[test]
    fn log_ticks_label_a_curve_inside_one_decade() {
        assert_eq!(
            log_ticks(11_000.0, 770_000.0),
            vec![20_000.0, 50_000.0, 100_000.0, 200_000.0, 500_000.0]
        );
        assert_eq!(log_ticks(0.9, 1.1), vec![1.0]);
    }

    /// Regression: a CI below zero on a log axis made plotters loop forever.
    #[test]
    fn log_axis_with_a_ci_below_zero_draws() {
        let mut fig = Figure::bands("t", String::new(), "x", "y");
        fig.log_y = true;
        fig.references = vec![Reference::horizontal(-5.0, "below 0")];
        let mut r = Report::new(
            &EXPERIMENTS[0],
            "log axis".to_string(),
            Settings {
                seed: 1,
                trials: 2,
                quick: true,
                set: Vec::new(),
            },
            fig,
        );
        let p = |x: f64, mean: f64, lo: f64| Point {
            x,
            mean,
            ci95: [lo, 2.0 * mean],
            n: 2,
            not_completed: 0,
        };
        r.series = vec![Series {
            name: "s".to_string(),
            points: vec![
                p(1.0, 300.0, -2000.0),
                p(2.0, 700.0, 100.0),
                p(3.0, f64::NAN, 0.0),
            ],
        }];
        let path =
            std::env::temp_dir().join(format!("antcov-plot-test-{}.png", std::process::id()));
        draw(&r, &path).unwrap();
        assert!(std::fs::metadata(&path).unwrap().len() > 1000);
        let _ = std::fs::remove_file(&path);
    }
}
