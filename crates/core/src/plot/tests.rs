use super::*;

#[test]
fn a_grid_draws_every_cell_its_labels_and_the_legend() {
    let rows = ["Hs 2 <lc>".to_owned(), "Hs 7.5 s5".to_owned()];
    let cols = [
        "0° 5 kn".to_owned(),
        "90° 25 kn".to_owned(),
        "180° 5 kn".to_owned(),
    ];
    let ok = |t: &str| {
        Some(GridCell {
            text: t.to_owned(),
            fill: "#a6d96a",
        })
    };
    let cells = [ok("0.99"), None, ok("0.12"), ok("0.98"), ok("0.50"), None];
    let svg = grids(
        "envelope",
        &[("#a6d96a", "meets")],
        &[Grid {
            caption: "nowcast",
            rows: &rows,
            cols: &cols,
            cells: &cells,
        }],
    );
    assert_eq!(svg.matches("<rect").count(), 1 + 1 + 6, "{svg}");
    assert_eq!(svg.matches("#e0e0e0").count(), 2);
    for text in [
        "0.99",
        "0.12",
        "0.50",
        "90°",
        "25 kn",
        "Hs 2 &lt;lc&gt;",
        "meets",
        "nowcast",
    ] {
        assert!(svg.contains(text), "{text}: {svg}");
    }
    assert!(svg.ends_with("</svg>\n"));
}

#[test]
fn a_map_draws_values_and_masked_cells_and_leaves_empty_ones_out() {
    let pixels = [
        Pixel::Value(-1.0),
        Pixel::Value(-1.0),
        Pixel::Masked,
        Pixel::Empty,
        Pixel::Value(1.0),
        Pixel::Value(f64::NAN),
    ];
    let svg = maps(
        "scan",
        "x (m)",
        "y (m)",
        &[Map {
            caption: "return <a>",
            unit: "m",
            x0: 0.0,
            y0: 0.0,
            cell: 10.0,
            nx: 3,
            ny: 2,
            pixels: &pixels,
            marks: &[(5.0, 5.0)],
        }],
    );
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("return &lt;a&gt;") && !svg.contains("NaN"));
    // Row 0: one run of the two equal blues, then the grey; row 1: the red alone.
    assert_eq!(svg.matches("fill=\"#2166ac\"").count(), 2, "{svg}"); // cell run + bar end
    assert_eq!(svg.matches("fill=\"#b2182b\"").count(), 2);
    assert_eq!(svg.matches("fill=\"#aaaaaa\"").count(), 2); // cell + legend
    assert_eq!(svg.matches("<circle").count(), 1);
}

#[test]
fn ticks_are_round_and_cover_the_range() {
    assert_eq!(ticks(0.0, 10.0, 5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
    let t = ticks(-0.37, 0.41, 4);
    assert!(t.first().unwrap() >= &-0.37 && t.last().unwrap() <= &0.41 && t.len() >= 3);
}

#[test]
fn a_panel_plot_is_well_formed_svg_with_its_labels() {
    let x = [0.0, 1.0, 2.0];
    let y = [0.0, 1.0, f64::NAN];
    let svg = panels(
        "t <1>",
        "time (s)",
        &[Panel {
            ylabel: "roll (deg)",
            series: vec![Series {
                label: "truth",
                x: &x,
                y: &y,
                color: "black",
            }],
        }],
    );
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("roll (deg)") && svg.contains("t &lt;1&gt;"));
    assert!(!svg.contains("NaN"));
}

#[test]
fn log_ticks_are_decades_or_one_two_five() {
    assert_eq!(log_ticks(-3.2, 0.1), vec![-3.0, -2.0, -1.0, 0.0]);
    let t = log_ticks(0.05, 0.9);
    // 2 and 5 lie inside [10^0.05, 10^0.9] = [1.12, 7.94].
    assert_eq!(t.len(), 2);
    // Under two decades (10 to 640 training runs): 1-2-5 steps, not just 10 and 100.
    let labels: Vec<String> = log_ticks(1.0, 640f64.log10())
        .into_iter()
        .map(fmt_log_tick)
        .collect();
    assert_eq!(labels, ["10", "20", "50", "100", "200", "500"]);
    assert!((t[0] - 2f64.log10()).abs() < 1e-12 && (t[1] - 5f64.log10()).abs() < 1e-12);
}

#[test]
fn a_band_is_one_closed_polygon_per_finite_run() {
    let x = [0.0, 1.0, 2.0, 3.0, 4.0];
    let lo = [-1.0, -1.0, f64::NAN, -1.0, -1.0];
    let hi = [1.0, 1.0, 1.0, 1.0, 1.0];
    let mid = [0.0; 5];
    let svg = charts(
        "band",
        XAxis::Shared,
        &[Chart {
            ylabel: "y (m)",
            xlabel: "t (s)",
            note: "voyage <a>",
            bands: vec![Band {
                label: "±5σ",
                x: &x,
                lo: &lo,
                hi: &hi,
                color: "steelblue",
            }],
            series: vec![Series {
                label: "mean",
                x: &x,
                y: &mid,
                color: "steelblue",
            }],
            yscale: YScale::Linear,
            xscale: YScale::Linear,
        }],
    );
    assert_eq!(svg.matches("<polygon").count(), 2);
    assert!(svg.contains("voyage &lt;a&gt;") && svg.contains("±5σ") && svg.contains("t (s)"));
    assert!(!svg.contains("NaN"));
}

#[test]
fn a_log_panel_leaves_out_non_positive_values_and_labels_decades() {
    let x = [0.0, 1.0, 2.0, 3.0];
    let y = [1e-3, 0.0, 1e-1, 1.0];
    let svg = charts(
        "pdf",
        XAxis::PerPanel,
        &[Chart {
            ylabel: "density",
            xlabel: "roll (deg)",
            series: vec![Series {
                label: "truth",
                x: &x,
                y: &y,
                color: "black",
            }],
            yscale: YScale::Log10,
            ..Chart::default()
        }],
    );
    // The zero breaks the line in two.
    assert_eq!(svg.matches("<polyline").count(), 2);
    assert!(svg.contains(">1e-3<") && svg.contains(">0.01<") && svg.contains(">1<"));
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
}

#[test]
fn a_log_x_panel_places_points_by_log10_and_labels_the_ticks() {
    let x = [10.0, 100.0, 1000.0];
    let y = [3.0, 2.0, 1.0];
    let svg = charts(
        "convergence",
        XAxis::PerPanel,
        &[Chart {
            ylabel: "L2 (m)",
            xlabel: "training runs",
            series: vec![Series {
                label: "27 probes",
                x: &x,
                y: &y,
                color: "black",
            }],
            xscale: YScale::Log10,
            ..Chart::default()
        }],
    );
    // Equal steps in log10 x: the middle point sits halfway between the ends.
    let line = svg.lines().find(|l| l.starts_with("<polyline")).unwrap();
    let pts: Vec<f64> = line
        .split('"')
        .nth(1)
        .unwrap()
        .split_whitespace()
        .map(|p| p.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!((pts[1] - 0.5 * (pts[0] + pts[2])).abs() < 0.2, "{pts:?}");
    assert!(svg.contains(">100<") && svg.contains(">1000<"));
}
