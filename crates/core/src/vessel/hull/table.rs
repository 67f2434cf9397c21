//! The hull section table as stored in TOML (`config/hulls/*.toml`): its header, provenance,
//! profile and rows ([`HullTable`]), the validating parser and the writer that keeps it
//! readable.

use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::*;

/// A hull section table as stored in TOML (`config/hulls/*.toml`). Lengths in metres.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HullTable {
    /// The hull's identity and extent.
    pub hull: HullHeader,
    /// Where the geometry came from (absent for hand-made tables such as test barges).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<SourceInfo>,
    /// How the table was made (absent for hand-made tables).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub import: Option<ImportInfo>,
    /// The hull's longitudinal profile (absent for hand-made tables; the waterline length then
    /// comes from the stations alone).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<Profile>,
    /// The sections, aft to forward (key `section`, an array of tables).
    #[serde(rename = "section")]
    pub sections: Vec<SectionRow>,
}

/// `[hull]`: name and longitudinal extent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HullHeader {
    /// A name for people and error messages.
    pub name: String,
    /// Length between perpendiculars (m); the FP is at `x = lpp_m`, midship at `lpp_m / 2`.
    pub lpp_m: f64,
    /// Aft end of the hull (m from AP; negative aft of the AP). The first strip starts here.
    pub x_aft_m: f64,
    /// Forward end of the hull (m from AP). The last strip ends here.
    pub x_fwd_m: f64,
}

/// `[source]`: the mesh a table was imported from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceInfo {
    /// The mesh path as given to the importer.
    pub path: String,
    /// Where the mesh comes from (a sentence for people).
    pub provenance: String,
    /// SHA-256 of the mesh file (hex), so a changed mesh is noticed.
    pub sha256: String,
    /// Number of triangles in the mesh.
    pub triangles: usize,
}

/// `[import]`: the command and parameters that made the table, and what the importer saw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportInfo {
    /// The command line that reproduces the table.
    pub command: String,
    /// Number of stations (sections).
    pub stations: usize,
    /// Uniform heights per section from its lowest to its highest point; absent: the heights
    /// of the section outline's own vertices (exact for the triangulation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub levels: Option<usize>,
    /// Station clustering toward the ends, in [0, 1): 0 uniform; the end spacing is
    /// `1 − end_clustering` times the mean spacing.
    pub end_clustering: f64,
    /// Spacing (m) of the heights of `[profile]`.
    pub profile_step_m: f64,
    /// Mesh x of the aft perpendicular (m); table x = mesh x − `x_ap_mesh_m`.
    pub x_ap_mesh_m: f64,
    /// Largest difference between the port and starboard half-breadths over all sections and
    /// heights where the outline has both sides (m): the mesh's asymmetry.
    pub max_asymmetry_m: f64,
}

/// `[profile]`: the hull's aft and forward ends at a set of heights (from horizontal slices of
/// the mesh): at height `z[k]` the hull spans `x_aft[k] ..= x_fwd[k]` (m from AP).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// Heights above baseline (m), strictly ascending, at least two.
    pub z: Vec<f64>,
    /// Aft end of the hull at each height (m from AP).
    pub x_aft: Vec<f64>,
    /// Forward end of the hull at each height (m from AP), ≥ `x_aft`.
    pub x_fwd: Vec<f64>,
}

impl Profile {
    /// Aft and forward ends at height `z`, linear between the heights; `None` outside them.
    pub fn ends_at(&self, z: f64) -> Option<(f64, f64)> {
        let zs = &self.z;
        if zs.len() < 2 || !(z >= zs[0] && z <= zs[zs.len() - 1]) {
            return None;
        }
        let j = zs.partition_point(|&v| v <= z).clamp(1, zs.len() - 1);
        let w = (z - zs[j - 1]) / (zs[j] - zs[j - 1]);
        let lerp = |v: &[f64]| v[j - 1] + w * (v[j] - v[j - 1]);
        Some((lerp(&self.x_aft), lerp(&self.x_fwd)))
    }

    fn validate(&self, hull: &HullHeader, path: &Path) -> Result<(), HullError> {
        let err = |what: String| HullError::Table {
            path: path.to_path_buf(),
            what: format!("profile: {what}"),
        };
        let n = self.z.len();
        if !(2..=MAX_LEVELS).contains(&n) {
            return Err(err(format!("z: {n} heights, need 2 ..= {MAX_LEVELS}")));
        }
        if self.x_aft.len() != n || self.x_fwd.len() != n {
            return Err(err(format!(
                "x_aft ({}) and x_fwd ({}) must have as many values as z ({n})",
                self.x_aft.len(),
                self.x_fwd.len()
            )));
        }
        let (lo, hi) = (hull.x_aft_m - 1e-3, hull.x_fwd_m + 1e-3);
        for k in 0..n {
            let (z, a, f) = (self.z[k], self.x_aft[k], self.x_fwd[k]);
            if !z.is_finite() || (k > 0 && z <= self.z[k - 1]) {
                return Err(err(format!("z: value {k} ({z}) not finite and ascending")));
            }
            if !(a.is_finite() && f.is_finite() && lo <= a && a <= f && f <= hi) {
                return Err(err(format!(
                    "value {k}: x_aft {a} ..= x_fwd {f} must be finite, ordered and within \
                     the hull ({} … {} m)",
                    hull.x_aft_m, hull.x_fwd_m
                )));
            }
        }
        Ok(())
    }
}

/// `[[section]]`: one transverse section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionRow {
    /// Station (m from AP), strictly ascending from section to section.
    pub x: f64,
    /// Heights above baseline (m), strictly ascending, at least two.
    pub z: Vec<f64>,
    /// Half-breadth at each height (m, ≥ 0): half the width of hull along the line at that
    /// height (max |y| of the outline where the section has no notch).
    pub half_breadth: Vec<f64>,
}

impl HullTable {
    /// Parses and validates a table from TOML text; `path` names it in errors.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, HullError> {
        let table: HullTable = toml::from_str(text).map_err(|source| HullError::Toml {
            path: path.to_path_buf(),
            source,
        })?;
        table.validate(path)?;
        Ok(table)
    }

    /// Reads and validates a table file.
    pub fn load(path: &Path) -> Result<Self, HullError> {
        let text = std::fs::read_to_string(path).map_err(|source| HullError::Io {
            what: "reading hull table",
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Checks every invariant the [`Hull`] relies on; `path` names the table in errors.
    pub fn validate(&self, path: &Path) -> Result<(), HullError> {
        let table_err = |what: String| HullError::Table {
            path: path.to_path_buf(),
            what,
        };
        let h = &self.hull;
        if !(h.lpp_m.is_finite() && h.lpp_m > 0.0) {
            return Err(table_err(format!(
                "hull.lpp_m must be finite and positive, is {}",
                h.lpp_m
            )));
        }
        if !(h.x_aft_m.is_finite() && h.x_fwd_m.is_finite() && h.x_aft_m < h.x_fwd_m) {
            return Err(table_err(format!(
                "hull.x_aft_m ({}) must be finite and below hull.x_fwd_m ({})",
                h.x_aft_m, h.x_fwd_m
            )));
        }
        if let Some(profile) = &self.profile {
            profile.validate(h, path)?;
        }
        if self.sections.is_empty() {
            return Err(table_err("no [[section]]".into()));
        }
        if self.sections.len() > MAX_SECTIONS {
            return Err(table_err(format!(
                "{} sections, more than the cap of {MAX_SECTIONS}",
                self.sections.len()
            )));
        }
        let mut prev_x = h.x_aft_m;
        for (index, s) in self.sections.iter().enumerate() {
            let err = |field: &'static str, what: String| HullError::Section {
                path: path.to_path_buf(),
                index,
                field,
                what,
            };
            if !s.x.is_finite() {
                return Err(err("x", format!("not finite ({})", s.x)));
            }
            if index == 0 && s.x <= h.x_aft_m {
                return Err(err(
                    "x",
                    format!("{} is not forward of hull.x_aft_m {}", s.x, h.x_aft_m),
                ));
            }
            if index > 0 && s.x <= prev_x {
                return Err(err(
                    "x",
                    format!("{} not ascending (previous section at {prev_x})", s.x),
                ));
            }
            if s.x >= h.x_fwd_m {
                return Err(err(
                    "x",
                    format!("{} is not aft of hull.x_fwd_m {}", s.x, h.x_fwd_m),
                ));
            }
            prev_x = s.x;
            if s.z.len() < 2 {
                return Err(err("z", format!("{} heights, need at least 2", s.z.len())));
            }
            if s.z.len() > MAX_LEVELS {
                return Err(err(
                    "z",
                    format!("{} heights, more than the cap of {MAX_LEVELS}", s.z.len()),
                ));
            }
            if s.half_breadth.len() != s.z.len() {
                return Err(err(
                    "half_breadth",
                    format!(
                        "{} values but z has {} (must be the same length)",
                        s.half_breadth.len(),
                        s.z.len()
                    ),
                ));
            }
            for (j, &z) in s.z.iter().enumerate() {
                if !z.is_finite() {
                    return Err(err("z", format!("value {j} is not finite ({z})")));
                }
                if j > 0 && z <= s.z[j - 1] {
                    return Err(err(
                        "z",
                        format!("not ascending at value {j} ({} then {z})", s.z[j - 1]),
                    ));
                }
            }
            for (j, &b) in s.half_breadth.iter().enumerate() {
                if !(b.is_finite() && b >= 0.0) {
                    return Err(err(
                        "half_breadth",
                        format!("value {j} must be finite and non-negative, is {b}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The table as TOML text: a comment, `[hull]`, `[source]`, `[import]` and one
    /// `[[section]]` per station with its arrays written to 0.1 mm.
    pub fn to_toml_string(&self) -> String {
        let q = |s: &str| toml::Value::String(s.to_owned()).to_string();
        let mut o = String::new();
        let _ = writeln!(
            o,
            "# Section table of the {} hull, written by `shipcast hull import`; do not edit by hand.",
            self.hull.name
        );
        o.push_str(
            "# Metres. x from the aft perpendicular, forward positive; z above the baseline;\n\
             # half_breadth = half the width of hull at height z, mirrored to both sides (max |y|\n\
             # of the outline where the section has no notch, as under a V-shaped deck).\n\
             # Each section stands for the strip between the midpoints to its neighbours; the first\n\
             # and last strips reach x_aft_m and x_fwd_m. tests/hull.rs re-imports the mesh and\n\
             # checks that this file is what the importer produces.\n\n",
        );
        let h = &self.hull;
        let _ = writeln!(o, "[hull]");
        let _ = writeln!(o, "name = {}", q(&h.name));
        let _ = writeln!(o, "lpp_m = {:?}", h.lpp_m);
        let _ = writeln!(o, "x_aft_m = {:?}", h.x_aft_m);
        let _ = writeln!(o, "x_fwd_m = {:?}", h.x_fwd_m);
        if let Some(s) = &self.source {
            let _ = writeln!(o, "\n[source]");
            let _ = writeln!(o, "path = {}", q(&s.path));
            let _ = writeln!(o, "provenance = {}", q(&s.provenance));
            let _ = writeln!(o, "sha256 = {}", q(&s.sha256));
            let _ = writeln!(o, "triangles = {}", s.triangles);
        }
        if let Some(i) = &self.import {
            let _ = writeln!(o, "\n[import]");
            let _ = writeln!(o, "command = {}", q(&i.command));
            let _ = writeln!(o, "stations = {}", i.stations);
            if let Some(levels) = i.levels {
                let _ = writeln!(o, "levels = {levels}");
            }
            let _ = writeln!(o, "end_clustering = {:?}", i.end_clustering);
            let _ = writeln!(o, "profile_step_m = {:?}", i.profile_step_m);
            let _ = writeln!(o, "x_ap_mesh_m = {:?}", i.x_ap_mesh_m);
            let _ = writeln!(o, "max_asymmetry_m = {:?}", i.max_asymmetry_m);
        }
        if let Some(p) = &self.profile {
            let _ = writeln!(o, "\n[profile]");
            write_array(&mut o, "z", &p.z);
            write_array(&mut o, "x_aft", &p.x_aft);
            write_array(&mut o, "x_fwd", &p.x_fwd);
        }
        for s in &self.sections {
            let _ = writeln!(o, "\n[[section]]");
            let _ = writeln!(o, "x = {:.4}", s.x);
            write_array(&mut o, "z", &s.z);
            write_array(&mut o, "half_breadth", &s.half_breadth);
        }
        o
    }

    /// Writes [`Self::to_toml_string`] to `path`.
    pub fn write(&self, path: &Path) -> Result<(), HullError> {
        std::fs::write(path, self.to_toml_string()).map_err(|source| HullError::Io {
            what: "writing hull table",
            path: path.to_path_buf(),
            source,
        })
    }
}

pub(super) fn write_array(o: &mut String, key: &str, values: &[f64]) {
    let _ = write!(o, "{key} = [");
    for (j, v) in values.iter().enumerate() {
        if j % 10 == 0 {
            o.push_str("\n    ");
        } else {
            o.push(' ');
        }
        let _ = write!(o, "{v:.4},");
    }
    o.push_str("\n]\n");
}

/// Rounds to 0.1 mm, the precision the table is written with (so the in-memory table of the
/// importer equals the file it writes, value for value).
pub(super) fn round4(v: f64) -> f64 {
    let r = (v * 1e4).round() / 1e4;
    if r == 0.0 { 0.0 } else { r }
}
