//! One picture of a forecaster over an envelope sweep (`evaluate --horizon --envelope`): every
//! cell of the grid in one table per verdict (the skill targets of the nowcast, +30 s and +60
//! s, and the ±2σ band over 0–60 s), coloured by whether the cell meets them and labelled with
//! its worst DoF's figure, so anyone can see at a glance where the forecast holds.
//!
//! Cells are named as `shipcast simulate --sweep --cells` names them
//! (`ck-h135-v20-hs7.5-tp15-lc`: manoeuvre, heading, speed, sea, crests); columns are heading ×
//! speed, rows sea × crests. Names that do not read so are left out of the picture (the
//! Markdown table still has them).

use shipcast_core::plot::{self, Grid, GridCell};

use super::{Acc, HorizonReport};

/// The envelope's skill targets: at `lead_s`, `linear` for heave and pitch, `other` for the rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkillTarget {
    pub lead_s: f64,
    pub linear: f64,
    pub other: f64,
}

/// The issue's targets: nowcast ≥ 0.95 / 0.9, +30 s ≥ 0.9 / 0.8, +60 s ≥ 0.85 / 0.7.
pub const SKILL_TARGETS: [SkillTarget; 3] = [
    SkillTarget {
        lead_s: 0.0,
        linear: 0.95,
        other: 0.9,
    },
    SkillTarget {
        lead_s: 30.0,
        linear: 0.9,
        other: 0.8,
    },
    SkillTarget {
        lead_s: 60.0,
        linear: 0.85,
        other: 0.7,
    },
];

/// ±2σ should hold the truth this often (fractions) at every lead to 60 s.
pub const COVERAGE_TARGET: (f64, f64) = (0.88, 0.98);

/// The DoFs held to the linear (stricter) targets.
const LINEAR: [&str; 2] = ["heave", "pitch"];

const MEETS: &str = "#a6d96a";
const NEAR: &str = "#fee08b";
const MISSES: &str = "#f46d43";

/// One cell's verdicts: per skill target the worst DoF's margin (skill − target; undefined
/// skills left out) and name, and the least and most ±2σ coverage over 0–60 s.
#[derive(Debug, Clone, PartialEq)]
pub struct CellVerdict {
    pub name: String,
    pub skill: Vec<Option<(f64, f64, String)>>,
    pub coverage: (f64, f64),
}

impl CellVerdict {
    /// The verdicts of one cell's report.
    pub fn of(name: &str, report: &HorizonReport) -> Self {
        let lead = |s: f64| ((s / report.dt).round() as usize).min(report.horizon);
        let skill = SKILL_TARGETS
            .iter()
            .map(|t| {
                let mut worst: Option<(f64, f64, String)> = None;
                for (d, dof) in report.dof_names.iter().enumerate() {
                    let v = report.main[d][lead(t.lead_s)].skill();
                    if !v.is_finite() {
                        continue;
                    }
                    let want = if LINEAR.contains(&dof.as_str()) {
                        t.linear
                    } else {
                        t.other
                    };
                    if worst.as_ref().is_none_or(|w| v - want < w.0) {
                        worst = Some((v - want, v, dof.clone()));
                    }
                }
                worst
            })
            .collect();
        let cov: Vec<f64> = report
            .main
            .iter()
            .flat_map(|row| row[..=lead(60.0)].iter().map(Acc::within_2sigma))
            .collect();
        let lo = cov.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = cov.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self {
            name: name.to_owned(),
            skill,
            coverage: (lo, hi),
        }
    }
}

/// `(column, row)` labels of a cell name (`ck-h135-v20-hs7.5-tp15-lc` → `("135° 20 kn", "ck Hs
/// 7.5 m Tp 15 s lc")`), or `None` when it is not a sweep cell's.
fn place(name: &str) -> Option<(String, String)> {
    let p: Vec<&str> = name.split('-').collect();
    let [man, h, v, hs, tp, crest] = p.as_slice() else {
        return None;
    };
    let h = h.strip_prefix('h')?;
    let v = v.strip_prefix('v')?;
    let hs = hs.strip_prefix("hs")?;
    let tp = tp.strip_prefix("tp")?;
    Some((
        format!("{h}° {v} kn"),
        format!("{man} Hs {hs} m Tp {tp} s {crest}"),
    ))
}

/// Sorts labels by the numbers in them (headings and speeds, sea heights), then as text.
fn numeric_key(label: &str) -> (Vec<i64>, String) {
    let nums = label
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|s| s.parse::<f64>().ok())
        .map(|v| (v * 100.0).round() as i64)
        .collect();
    (nums, label.to_owned())
}

/// The overview SVG of `cells` (`None` when no name reads as a sweep cell's).
pub fn svg(title: &str, cells: &[CellVerdict]) -> Option<String> {
    let placed: Vec<(&CellVerdict, String, String)> = cells
        .iter()
        .filter_map(|c| place(&c.name).map(|(col, row)| (c, col, row)))
        .collect();
    if placed.is_empty() {
        return None;
    }
    let mut cols: Vec<String> = placed.iter().map(|p| p.1.clone()).collect();
    let mut rows: Vec<String> = placed.iter().map(|p| p.2.clone()).collect();
    for v in [&mut cols, &mut rows] {
        v.sort_by_key(|l| numeric_key(l));
        v.dedup();
    }
    let at = |c: &str, r: &str| {
        let i = rows.iter().position(|x| x == r).unwrap_or(0);
        let j = cols.iter().position(|x| x == c).unwrap_or(0);
        i * cols.len() + j
    };
    let mut tables: Vec<(String, Vec<Option<GridCell>>)> = Vec::new();
    for (k, t) in SKILL_TARGETS.iter().enumerate() {
        let mut grid = vec![None; rows.len() * cols.len()];
        for (c, col, row) in &placed {
            grid[at(col, row)] = c.skill[k].as_ref().map(|(margin, v, dof)| GridCell {
                text: format!("{} {}", short(dof), skill_text(*v)),
                fill: verdict(*margin, 0.1),
            });
        }
        let when = if t.lead_s == 0.0 {
            "nowcast".to_owned()
        } else {
            format!("+{:.0} s", t.lead_s)
        };
        tables.push((
            format!(
                "skill {when} (target {} heave and pitch, {} the others): the worst DoF",
                t.linear, t.other
            ),
            grid,
        ));
    }
    let mut grid = vec![None; rows.len() * cols.len()];
    let (lo, hi) = COVERAGE_TARGET;
    for (c, col, row) in &placed {
        let (a, b) = c.coverage;
        let margin = (a - lo).min(hi - b);
        grid[at(col, row)] = a.is_finite().then(|| GridCell {
            text: format!("{:.0}–{:.0}", 100.0 * a, 100.0 * b),
            fill: verdict(margin, 0.05),
        });
    }
    tables.push((
        format!(
            "±2σ holds the truth (target {:.0}–{:.0} % at every lead to 60 s): least–most %",
            100.0 * lo,
            100.0 * hi
        ),
        grid,
    ));
    let grids: Vec<Grid> = tables
        .iter()
        .map(|(caption, cells)| Grid {
            caption,
            rows: &rows,
            cols: &cols,
            cells,
        })
        .collect();
    Some(plot::grids(
        title,
        &[
            (MEETS, "meets the target"),
            (NEAR, "misses it by less than 0.1 (skill) or 5 points (±2σ)"),
            (MISSES, "misses it by more"),
        ],
        &grids,
    ))
}

fn verdict(margin: f64, near: f64) -> &'static str {
    if margin >= 0.0 {
        MEETS
    } else if margin >= -near {
        NEAR
    } else {
        MISSES
    }
}

/// A DoF's name in two letters or so, for a cell.
fn short(dof: &str) -> &str {
    match dof {
        "heave" => "hv",
        "roll" => "rl",
        "pitch" => "pt",
        "yaw" => "yw",
        "yaw_rate" => "r",
        other => other,
    }
}

/// A skill for a cell: two decimals, or "<−9" for the very negative ones (they do not fit).
fn skill_text(v: f64) -> String {
    if v < -9.0 {
        "<−9".to_owned()
    } else {
        format!("{v:.2}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn verdict(name: &str, nowcast: f64, coverage: (f64, f64)) -> CellVerdict {
        CellVerdict {
            name: name.to_owned(),
            skill: vec![
                Some((nowcast - 0.9, nowcast, "roll".to_owned())),
                None,
                Some((-30.0, -29.1, "u".to_owned())),
            ],
            coverage,
        }
    }

    #[test]
    fn cells_land_in_their_row_and_column_coloured_by_verdict() {
        assert_eq!(
            place("ck-h135-v20-hs7.5-tp15-lc"),
            Some(("135° 20 kn".into(), "ck Hs 7.5 m Tp 15 s lc".into()))
        );
        assert_eq!(place("ss7-beam"), None);
        let cells = [
            verdict("ck-h0-v5-hs2-tp7-s5", 0.95, (0.9, 0.97)),
            verdict("ck-h180-v25-hs2-tp7-s5", 0.85, (0.7, 0.99)),
            verdict("ck-h45-v12.5-hs7.5-tp15-lc", 0.5, (0.87, 0.95)),
            verdict("not-a-cell", 1.0, (0.9, 0.9)),
        ];
        let svg = svg("envelope", &cells).expect("cells");
        // Columns by heading then speed, rows by sea.
        let (a, b, c) = (
            svg.find(">0°<").unwrap(),
            svg.find(">45°<").unwrap(),
            svg.find(">180°<").unwrap(),
        );
        assert!(a < b && b < c);
        assert!(svg.find("Hs 2 m").unwrap() < svg.find("Hs 7.5 m").unwrap());
        for text in [
            "rl 0.95",
            "rl 0.85",
            "rl 0.50",
            "u &lt;−9",
            "90–97",
            "70–99",
            "87–95",
        ] {
            assert!(svg.contains(text), "{text}");
        }
        // 3 cells in 3 columns × 2 rows: 3 empty cells in each of the 4 tables, plus the
        // second table's 3 undefined ones.
        assert_eq!(svg.matches("#e0e0e0").count(), 4 * 3 + 3);
        assert!(svg.contains(MEETS) && svg.contains(NEAR) && svg.contains(MISSES));
        assert!(!svg.contains("not-a-cell"));
        assert_eq!(super::svg("x", &cells[3..]), None);
    }
}
