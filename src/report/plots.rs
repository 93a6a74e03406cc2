//! The run's figures as SVG, drawn with plotters' SVG backend (no font libraries: labels are
//! SVG text). One file per figure; figures with a panel per phalanx put them side by side.

use plotters::prelude::*;

use super::error::ReportError;
use crate::paper::Logistic;
use crate::score::{FingertipPose, LogisticFit, LogisticReport, RunReport};
use crate::{PerPhalanx, PerSource, Phalanx, Source};

/// One SVG figure and the file name it is meant for.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub file_name: String,
    pub svg: String,
}

const TRUTH: RGBColor = BLACK;
const TABLE1: RGBColor = RGBColor(150, 150, 150);
/// Each source's legend name and colour.
const SOURCE_STYLE: PerSource<(&str, RGBColor)> = PerSource {
    laser: ("laser", RGBColor(200, 40, 40)),
    white_light: ("white light", RGBColor(40, 80, 200)),
    inclinometer: ("inclinometer", RGBColor(30, 150, 60)),
};

enum Series {
    Line {
        label: String,
        colour: RGBColor,
        points: Vec<(f64, f64)>,
    },
    Markers {
        label: String,
        colour: RGBColor,
        points: Vec<(f64, f64)>,
    },
}

impl Series {
    fn points(&self) -> &[(f64, f64)] {
        match self {
            Series::Line { points, .. } | Series::Markers { points, .. } => points,
        }
    }
}

struct Panel {
    title: String,
    series: Vec<Series>,
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad, hi + pad)
}

fn draw(name: &str, x_desc: &str, y_desc: &str, panels: Vec<Panel>) -> Result<Figure, ReportError> {
    let err = |e: &dyn std::fmt::Display| ReportError::Plot {
        figure: name.to_string(),
        message: e.to_string(),
    };
    let mut svg = String::new();
    {
        let width = 460 * panels.len() as u32;
        let root = SVGBackend::with_string(&mut svg, (width, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let areas = root.split_evenly((1, panels.len()));
        for (area, panel) in areas.iter().zip(&panels) {
            let (x0, x1) = range(
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.points().iter().map(|p| p.0)),
            );
            let (y0, y1) = range(
                panel
                    .series
                    .iter()
                    .flat_map(|s| s.points().iter().map(|p| p.1)),
            );
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, ("sans-serif", 18))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(48)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .light_line_style(WHITE.mix(0.0))
                .draw()
                .map_err(|e| err(&e))?;
            for s in &panel.series {
                match s {
                    Series::Line {
                        label,
                        colour,
                        points,
                    } => {
                        let c = *colour;
                        chart
                            .draw_series(LineSeries::new(points.iter().copied(), c.stroke_width(2)))
                            .map_err(|e| err(&e))?
                            .label(label.as_str())
                            .legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                            });
                    }
                    Series::Markers {
                        label,
                        colour,
                        points,
                    } => {
                        let c = *colour;
                        chart
                            .draw_series(points.iter().map(|&p| Circle::new(p, 3, c.filled())))
                            .map_err(|e| err(&e))?
                            .label(label.as_str())
                            .legend(move |(x, y)| Circle::new((x + 9, y), 3, c.filled()));
                    }
                }
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(Figure {
        file_name: format!("{name}.svg"),
        svg,
    })
}

fn dense(f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=360)
        .map(|i| 0.5 * i as f64)
        .map(|t| (t, f(t)))
        .collect()
}

/// The nominal finger's laws, then each source's, with their legend names and colours.
fn laws(l: &LogisticReport) -> Vec<(&'static str, RGBColor, &PerPhalanx<Option<LogisticFit>>)> {
    let mut v = vec![("truth (nominal finger)", TRUTH, &l.truth)];
    for (source, laws) in l.sources.iter() {
        let (name, colour) = SOURCE_STYLE[source];
        v.push((name, colour, laws));
    }
    v
}

fn law_of(l: &PerPhalanx<Option<LogisticFit>>, p: Phalanx) -> Option<Logistic> {
    l[p].map(|f| f.coefficients)
}

/// The angles `source` measured of phalanx `p`, against motor rotation.
fn measured(r: &RunReport, source: Source, p: Phalanx) -> Vec<(f64, f64)> {
    r.poses
        .iter()
        .filter_map(|pose| {
            pose.sources[source]
                .measured_deg
                .map(|m| (pose.motor_deg, m[p]))
        })
        .collect()
}

/// Every figure of a run: angles (Fig. 10), standard deviation (Fig. 11), logistic fits
/// (Figs. 12–14), derivatives (Fig. 15), fingertip trajectory (Fig. 17).
pub fn figures(r: &RunReport) -> Result<Vec<Figure>, ReportError> {
    let mut out = vec![angles(r)?, std_dev(r)?];
    for p in Phalanx::ALL {
        out.push(logistic(r, p)?);
    }
    out.push(derivatives(r)?);
    out.push(fingertip(r)?);
    if let Some(h) = &r.hysteresis {
        out.push(loops(h)?);
    }
    Ok(out)
}

/// Fig. 10: the angles each source measured, and the truth of the laser's run.
fn angles(r: &RunReport) -> Result<Figure, ReportError> {
    let panels = Phalanx::ALL
        .iter()
        .map(|&p| {
            let mut series = vec![Series::Line {
                label: "truth (laser run)".into(),
                colour: TRUTH,
                points: r
                    .poses
                    .iter()
                    .map(|pose| (pose.motor_deg, pose.sources.laser.truth_deg[p]))
                    .collect(),
            }];
            for (source, (name, colour)) in SOURCE_STYLE.iter() {
                series.push(Series::Markers {
                    label: name.to_string(),
                    colour: *colour,
                    points: measured(r, source, p),
                });
            }
            Panel {
                title: p.name().into(),
                series,
            }
        })
        .collect();
    draw("angles", "motor rotation (°)", "joint angle (°)", panels)
}

/// Each joint's hysteresis loop: the nominal finger's angle closing and reopening, and each
/// source's measured angles both ways (reopening in the lighter shade).
fn loops(h: &crate::score::Hysteresis) -> Result<Figure, ReportError> {
    let curve = |ys: &[Option<f64>]| -> Vec<(f64, f64)> {
        h.motor_deg
            .iter()
            .zip(ys)
            .filter_map(|(x, y)| y.map(|y| (*x, y)))
            .collect()
    };
    let lighter = |c: RGBColor| RGBColor(c.0 / 2 + 128, c.1 / 2 + 128, c.2 / 2 + 128);
    let panels = Phalanx::ALL
        .iter()
        .map(|&p| {
            let truth = &h.truth[p];
            let mut series = vec![
                Series::Line {
                    label: "truth closing".into(),
                    colour: TRUTH,
                    points: curve(&truth.closing_deg),
                },
                Series::Line {
                    label: "truth reopening".into(),
                    colour: TABLE1,
                    points: curve(&truth.reopening_deg),
                },
            ];
            for (source, (name, colour)) in SOURCE_STYLE.iter() {
                let measured = &h.sources[source][p];
                series.push(Series::Markers {
                    label: format!("{name} closing"),
                    colour: *colour,
                    points: curve(&measured.closing_deg),
                });
                series.push(Series::Markers {
                    label: format!("{name} reopening"),
                    colour: lighter(*colour),
                    points: curve(&measured.reopening_deg),
                });
            }
            Panel {
                title: p.name().into(),
                series,
            }
        })
        .collect();
    draw(
        "hysteresis",
        "motor rotation (°)",
        "joint angle (°)",
        panels,
    )
}

/// Fig. 11: the sources' spread, and what run-to-run repeatability alone gives.
fn std_dev(r: &RunReport) -> Result<Figure, ReportError> {
    let panels = Phalanx::ALL
        .iter()
        .map(|&p| Panel {
            title: p.name().into(),
            series: vec![
                Series::Line {
                    label: "std dev of the sources".into(),
                    colour: TRUTH,
                    points: r
                        .poses
                        .iter()
                        .filter_map(|pose| pose.std_dev_deg[p].map(|v| (pose.motor_deg, v)))
                        .collect(),
                },
                Series::Line {
                    label: "std dev of the runs' truths".into(),
                    colour: TABLE1,
                    points: r
                        .poses
                        .iter()
                        .filter_map(|pose| pose.truth_std_dev_deg[p].map(|v| (pose.motor_deg, v)))
                        .collect(),
                },
            ],
        })
        .collect();
    draw(
        "std_dev",
        "motor rotation (°)",
        "standard deviation (°)",
        panels,
    )
}

/// Figs. 12–14, one per phalanx: the sources' points and every fitted law.
fn logistic(r: &RunReport, p: Phalanx) -> Result<Figure, ReportError> {
    let mut series = Vec::new();
    for (source, (name, colour)) in SOURCE_STYLE.iter() {
        series.push(Series::Markers {
            label: format!("{name} data"),
            colour: *colour,
            points: measured(r, source, p),
        });
    }
    for (name, colour, l) in laws(&r.logistic) {
        if let Some(law) = law_of(l, p) {
            series.push(Series::Line {
                label: format!("{name} fit"),
                colour,
                points: dense(|t| law.eval(t)),
            });
        }
    }
    let t1 = r.logistic.paper[p];
    series.push(Series::Line {
        label: "Table 1".into(),
        colour: TABLE1,
        points: dense(|t| t1.eval(t)),
    });
    draw(
        &format!("logistic_{p}"),
        "motor rotation (°)",
        "joint angle (°)",
        vec![Panel {
            title: format!("{p} — eq. 10"),
            series,
        }],
    )
}

/// Fig. 15: the derivatives of the laws.
fn derivatives(r: &RunReport) -> Result<Figure, ReportError> {
    let panels = Phalanx::ALL
        .iter()
        .map(|&p| {
            let mut series: Vec<Series> = laws(&r.logistic)
                .into_iter()
                .filter_map(|(name, colour, l)| {
                    law_of(l, p).map(|law| Series::Line {
                        label: name.to_string(),
                        colour,
                        points: dense(|t| law.derivative(t)),
                    })
                })
                .collect();
            let t1 = r.logistic.paper[p];
            series.push(Series::Line {
                label: "Table 1".into(),
                colour: TABLE1,
                points: dense(|t| t1.derivative(t)),
            });
            Panel {
                title: p.name().into(),
                series,
            }
        })
        .collect();
    draw(
        "derivatives",
        "motor rotation (°)",
        "dθ/dθmotor (°/°)",
        panels,
    )
}

/// Fig. 17: the fingertip's trajectory (eqs. 11–12).
fn fingertip(r: &RunReport) -> Result<Figure, ReportError> {
    let tip = |f: &dyn Fn(&FingertipPose) -> Option<[f64; 2]>| -> Vec<(f64, f64)> {
        r.fingertip
            .iter()
            .filter_map(|p| f(p).map(|v| (v[0], v[1])))
            .collect()
    };
    let mut series = vec![
        Series::Line {
            label: "truth law (eq. 12)".into(),
            colour: TRUTH,
            points: tip(&|p| p.truth_law_mm),
        },
        Series::Line {
            label: "Table 1 law".into(),
            colour: TABLE1,
            points: tip(&|p| Some(p.table1_law_mm)),
        },
    ];
    for (source, (name, colour)) in SOURCE_STYLE.iter() {
        series.push(Series::Markers {
            label: format!("{name} (eq. 11)"),
            colour: *colour,
            points: tip(&|p| p.sources_mm[source]),
        });
    }
    draw(
        "fingertip",
        "x (mm)",
        "y (mm)",
        vec![Panel {
            title: "fingertip trajectory".into(),
            series,
        }],
    )
}

/// A parameter sweep's sensitivity curves: per phalanx, each source's RMS error (all poses
/// and trials) against the swept value, with the upper end of its 95 % confidence interval.
/// `points` are (value, study) in grid order; several points may share a value when other
/// keys vary too, so only markers are drawn then.
pub fn sensitivity(
    key: &str,
    points: &[(f64, &crate::study::StudySummary)],
) -> Result<Figure, ReportError> {
    let mut xs: Vec<f64> = points.iter().map(|p| p.0).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let one_key = xs.len() == points.len();
    let panels = Phalanx::ALL
        .iter()
        .map(|&p| {
            let mut series = Vec::new();
            for (source, (name, colour)) in SOURCE_STYLE.iter() {
                let at = |f: &dyn Fn(&crate::study::Distribution) -> f64| -> Vec<(f64, f64)> {
                    let mut v: Vec<(f64, f64)> = points
                        .iter()
                        .filter_map(|(x, st)| st.error_deg[source][p].map(|d| (*x, f(&d))))
                        .collect();
                    v.sort_by(|a, b| a.0.total_cmp(&b.0));
                    v
                };
                let rms = at(&|d| d.rms);
                if one_key {
                    series.push(Series::Line {
                        label: format!("{name} RMS"),
                        colour: *colour,
                        points: rms.clone(),
                    });
                }
                series.push(Series::Markers {
                    label: format!("{name} RMS, 95 % upper"),
                    colour: RGBColor(colour.0 / 2 + 127, colour.1 / 2 + 127, colour.2 / 2 + 127),
                    points: at(&|d| d.rms_ci95[1]),
                });
                if !one_key {
                    series.push(Series::Markers {
                        label: format!("{name} RMS"),
                        colour: *colour,
                        points: rms,
                    });
                }
            }
            Panel {
                title: p.name().to_string(),
                series,
            }
        })
        .collect();
    let safe: String = key
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    draw(
        &format!("sensitivity_{safe}"),
        key,
        "RMS error against truth (°)",
        panels,
    )
}

/// One bar of a budget figure: its segments (label, mean square in deg²), stacked up from zero
/// where positive and down from zero where negative.
struct Bar {
    label: String,
    segments: Vec<(usize, f64)>,
}

/// The error budget as stacked bars, one figure per source (`budget_<source>.svg`), a panel
/// per phalanx: a bar for the whole sweep, then one per pose. Each bar is the all-on mean
/// square error (deg²) split into the all-off floor, each term's own part (the term alone
/// above the floor) and the interaction (what the terms alone leave over, possibly
/// negative): mean squares add, RMS errors do not.
pub fn budget_figures(b: &crate::study::Budget) -> Result<Vec<Figure>, ReportError> {
    let mut names = vec!["floor (all off)".to_string()];
    names.extend(b.terms.iter().cloned());
    names.push("interaction".to_string());
    let colour = |k: usize| -> RGBColor {
        if k == 0 {
            RGBColor(190, 190, 190)
        } else if k == names.len() - 1 {
            RGBColor(60, 60, 60)
        } else {
            let c = Palette99::pick(k - 1).to_rgba();
            RGBColor(c.0, c.1, c.2)
        }
    };
    let bar = |label: String, pb: &crate::study::PhalanxBudget| {
        let floor = pb.all_off.rms_deg.powi(2);
        let mut segments = vec![(0, floor)];
        for (k, t) in pb.terms.iter().enumerate() {
            segments.push((k + 1, t.alone.rms_deg.powi(2) - floor));
        }
        segments.push((pb.terms.len() + 1, pb.interaction_deg2));
        Bar { label, segments }
    };
    let mut out = Vec::new();
    for source in Source::ALL {
        let panels: Vec<(Phalanx, Vec<Bar>)> = Phalanx::ALL
            .iter()
            .map(|&p| {
                let mut bars = Vec::new();
                if let Some(pb) = &b.error_deg[source][p] {
                    bars.push(bar("sweep".into(), pb));
                }
                for pose in &b.poses {
                    if let Some(pb) = &pose.error_deg[source][p] {
                        bars.push(bar(format!("{:.0}°", pose.motor_deg), pb));
                    }
                }
                (p, bars)
            })
            .collect();
        if panels.iter().all(|(_, bars)| bars.is_empty()) {
            continue;
        }
        let name = format!("budget_{source}");
        let err = |e: &dyn std::fmt::Display| ReportError::Plot {
            figure: name.clone(),
            message: e.to_string(),
        };
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, (460 * 3, 460)).into_drawing_area();
            root.fill(&WHITE).map_err(|e| err(&e))?;
            let areas = root.split_evenly((1, 3));
            for (area, (p, bars)) in areas.iter().zip(&panels) {
                let extent = |sign: f64| {
                    bars.iter()
                        .map(|b| {
                            b.segments
                                .iter()
                                .map(|s| s.1 * sign)
                                .filter(|v| *v > 0.0)
                                .sum::<f64>()
                        })
                        .fold(0.0, f64::max)
                };
                let (lo, hi) = (-extent(-1.0), extent(1.0));
                let pad = ((hi - lo) * 0.05).max(1e-9);
                // Head room for the legend above the bars.
                let head = (hi - lo) * 0.4;
                let n = bars.len().max(1);
                let mut chart = ChartBuilder::on(area)
                    .caption(format!("{source}, {p}"), ("sans-serif", 18))
                    .margin(12)
                    .x_label_area_size(36)
                    .y_label_area_size(56)
                    .build_cartesian_2d(-0.5..n as f64 - 0.5, (lo - pad)..(hi + pad + head))
                    .map_err(|e| err(&e))?;
                let labels: Vec<String> = bars.iter().map(|b| b.label.clone()).collect();
                chart
                    .configure_mesh()
                    .x_labels(n)
                    .x_label_formatter(&|x| {
                        let k = x.round();
                        if (x - k).abs() < 1e-6 && k >= 0.0 {
                            labels.get(k as usize).cloned().unwrap_or_default()
                        } else {
                            String::new()
                        }
                    })
                    .x_desc("the sweep, then each pose (motor)")
                    .y_desc("mean square error (deg²)")
                    .light_line_style(WHITE.mix(0.0))
                    .draw()
                    .map_err(|e| err(&e))?;
                for (k, label) in names.iter().enumerate() {
                    let c = colour(k);
                    let mut rects = Vec::new();
                    for (i, b) in bars.iter().enumerate() {
                        // Where this segment starts: the same-signed segments before it.
                        let Some(&(_, v)) = b.segments.iter().find(|s| s.0 == k) else {
                            continue;
                        };
                        let base: f64 = b
                            .segments
                            .iter()
                            .take_while(|s| s.0 != k)
                            .map(|s| s.1)
                            .filter(|w| w.signum() == v.signum())
                            .sum();
                        let x = i as f64;
                        rects.push(Rectangle::new(
                            [(x - 0.35, base), (x + 0.35, base + v)],
                            c.filled(),
                        ));
                    }
                    chart
                        .draw_series(rects)
                        .map_err(|e| err(&e))?
                        .label(label.as_str())
                        .legend(move |(x, y)| {
                            Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled())
                        });
                }
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperMiddle)
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 12))
                    .draw()
                    .map_err(|e| err(&e))?;
            }
            root.present().map_err(|e| err(&e))?;
        }
        out.push(Figure {
            file_name: format!("{name}.svg"),
            svg,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_empty_series_gets_a_unit_range() {
        assert_eq!(super::range(std::iter::empty()), (0.0, 1.0));
        let (lo, hi) = super::range([1.0, 3.0].into_iter());
        assert!(lo < 1.0 && hi > 3.0);
    }
}
