//! The hull the simulator uses ([`Hull`], loaded from a table) and the per-section half-plane
//! clip on its hot path ([`Section::submerged`]): the submerged area and centroid of each
//! section under the local waterline, every time step.

use std::path::Path;

use super::*;

/// Submerged part of a section: area (m²) and its centroid (y, z) in section coordinates.
/// When the area is zero the centroid is reported as (0, 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SectionCut {
    /// Area (m²).
    pub area: f64,
    /// Centroid y (m, to port).
    pub y: f64,
    /// Centroid z (m above baseline).
    pub z: f64,
}

/// One transverse section, ready for the per-step clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Station (m from AP).
    pub x: f64,
    /// Integration weight along x (m): the width of the strip this section stands for
    /// (midpoints to the neighbours; the end strips reach the hull's ends). The weights of a
    /// hull sum to its length.
    pub dx: f64,
    z: Vec<f64>,
    half_breadth: Vec<f64>,
    /// Closed outline, counter-clockwise in (y, z): port side upward, starboard downward.
    outline: Vec<[f64; 2]>,
    full: SectionCut,
    /// Bounding box: y_min, y_max, z_min, z_max.
    bbox: [f64; 4],
}

impl Section {
    /// Builds a section from validated arrays (see [`HullTable::validate`]).
    fn from_row(row: &SectionRow, dx: f64) -> Self {
        let n = row.z.len();
        let mut outline: Vec<[f64; 2]> = Vec::with_capacity(2 * n);
        for j in 0..n {
            outline.push([row.half_breadth[j], row.z[j]]);
        }
        for j in (0..n).rev() {
            outline.push([-row.half_breadth[j], row.z[j]]);
        }
        outline.dedup();
        while outline.len() > 1 && outline.first() == outline.last() {
            outline.pop();
        }
        let ymax = row.half_breadth.iter().fold(0.0_f64, |a, &b| a.max(b));
        let bbox = [-ymax, ymax, row.z[0], row.z[n - 1]];
        let mut s = Self {
            x: row.x,
            dx,
            z: row.z.clone(),
            half_breadth: row.half_breadth.clone(),
            outline,
            full: SectionCut::default(),
            bbox,
        };
        s.full = s.clip(0.0, 1.0, f64::INFINITY);
        s
    }

    /// Heights of the table (m above baseline, ascending).
    pub fn z(&self) -> &[f64] {
        &self.z
    }

    /// Half-breadths of the table (m), one per height.
    pub fn half_breadth(&self) -> &[f64] {
        &self.half_breadth
    }

    /// The closed outline polygon `[y, z]`, counter-clockwise (port side up, starboard down);
    /// the last point connects back to the first.
    pub fn outline(&self) -> &[[f64; 2]] {
        &self.outline
    }

    /// Lowest point of the section (m above baseline).
    pub fn z_min(&self) -> f64 {
        self.bbox[2]
    }

    /// Highest point of the section (m above baseline).
    pub fn z_max(&self) -> f64 {
        self.bbox[3]
    }

    /// Area and centroid of the whole section.
    pub fn full(&self) -> SectionCut {
        self.full
    }

    /// Half-breadth at height `z` (m), linear between the table's heights, 0 outside them.
    pub fn half_breadth_at(&self, z: f64) -> f64 {
        let zs = &self.z;
        if !(z >= zs[0] && z <= zs[zs.len() - 1]) {
            return 0.0;
        }
        let j = zs.partition_point(|&v| v <= z).clamp(1, zs.len() - 1);
        let (z0, z1) = (zs[j - 1], zs[j]);
        let (b0, b1) = (self.half_breadth[j - 1], self.half_breadth[j]);
        b0 + (z - z0) / (z1 - z0) * (b1 - b0)
    }

    /// The part of the section where `ny·y + nz·z <= c`: its area and centroid.
    ///
    /// `(ny, nz)` need not be a unit vector. The simulator passes the tilted waterline of a
    /// heeled, heaving ship in the section's own (y to port, z up) coordinates. O(points), no
    /// allocation: a one-plane Sutherland–Hodgman clip of the outline streamed straight into
    /// the shoelace sums. A half-plane that misses the section's bounding box returns at once.
    pub fn submerged(&self, ny: f64, nz: f64, c: f64) -> SectionCut {
        let [y0, y1, z0, z1] = self.bbox;
        let (ylo, yhi) = if ny >= 0.0 { (y0, y1) } else { (y1, y0) };
        let (zlo, zhi) = if nz >= 0.0 { (z0, z1) } else { (z1, z0) };
        if ny * yhi + nz * zhi <= c {
            return self.full;
        }
        if ny * ylo + nz * zlo >= c {
            return SectionCut::default();
        }
        self.clip(ny, nz, c)
    }

    pub(super) fn clip(&self, ny: f64, nz: f64, c: f64) -> SectionCut {
        let pts = &self.outline;
        let Some(&last) = pts.last() else {
            return SectionCut::default();
        };
        let mut acc = Shoelace::default();
        let mut prev = last;
        let mut dprev = ny * prev[0] + nz * prev[1] - c;
        for &cur in pts {
            let dcur = ny * cur[0] + nz * cur[1] - c;
            if dcur <= 0.0 {
                if dprev > 0.0 {
                    acc.push(cut_point(prev, cur, dprev, dcur));
                }
                acc.push(cur);
            } else if dprev <= 0.0 {
                acc.push(cut_point(prev, cur, dprev, dcur));
            }
            prev = cur;
            dprev = dcur;
        }
        acc.finish()
    }

    /// Length (m) of the section outline inside `ny·y + nz·z <= c`: the wetted girth (the
    /// waterline chord is not part of it; a submerged deck is). Not for the hot path.
    pub fn wetted_girth(&self, ny: f64, nz: f64, c: f64) -> f64 {
        let pts = &self.outline;
        let Some(&last) = pts.last() else { return 0.0 };
        let mut prev = last;
        let mut dprev = ny * prev[0] + nz * prev[1] - c;
        let mut girth = 0.0;
        for &cur in pts {
            let dcur = ny * cur[0] + nz * cur[1] - c;
            let len = (cur[0] - prev[0]).hypot(cur[1] - prev[1]);
            let wet = match (dprev <= 0.0, dcur <= 0.0) {
                (true, true) => 1.0,
                (false, false) => 0.0,
                (true, false) => dprev / (dprev - dcur),
                (false, true) => dcur / (dcur - dprev),
            };
            girth += wet * len;
            prev = cur;
            dprev = dcur;
        }
        girth
    }
}

pub(super) fn cut_point(p: [f64; 2], q: [f64; 2], dp: f64, dq: f64) -> [f64; 2] {
    let t = dp / (dp - dq);
    [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])]
}

/// Streaming shoelace sums of a polygon given vertex by vertex.
#[derive(Default)]
pub(super) struct Shoelace {
    first: [f64; 2],
    last: [f64; 2],
    started: bool,
    a2: f64,
    my: f64,
    mz: f64,
}

impl Shoelace {
    #[inline]
    fn edge(&mut self, p: [f64; 2], q: [f64; 2]) {
        let cr = p[0] * q[1] - q[0] * p[1];
        self.a2 += cr;
        self.my += (p[0] + q[0]) * cr;
        self.mz += (p[1] + q[1]) * cr;
    }

    #[inline]
    fn push(&mut self, p: [f64; 2]) {
        if self.started {
            self.edge(self.last, p);
        } else {
            self.first = p;
            self.started = true;
        }
        self.last = p;
    }

    fn finish(mut self) -> SectionCut {
        if !self.started {
            return SectionCut::default();
        }
        self.edge(self.last, self.first);
        let area = 0.5 * self.a2;
        if area <= 0.0 {
            return SectionCut::default();
        }
        SectionCut {
            area,
            y: self.my / (6.0 * area),
            z: self.mz / (6.0 * area),
        }
    }
}

/// A hull: its sections aft to forward and the metadata hydrostatics need.
#[derive(Debug, Clone, PartialEq)]
pub struct Hull {
    /// Name for people and error messages.
    pub name: String,
    /// Length between perpendiculars (m); AP at x = 0, FP at x = `lpp`.
    pub lpp: f64,
    /// Aft end of the hull (m from AP).
    pub x_aft: f64,
    /// Forward end of the hull (m from AP).
    pub x_fwd: f64,
    /// Sections, aft to forward.
    pub sections: Vec<Section>,
    /// Longitudinal profile, if the table has one.
    pub profile: Option<Profile>,
}

impl Hull {
    /// Loads and validates a hull table file (`config/hulls/*.toml`).
    pub fn load(path: &Path) -> Result<Self, HullError> {
        Self::from_table(&HullTable::load(path)?, path)
    }

    /// Builds the hull from a table, validating it first ([`HullTable::validate`]; `path`
    /// names the table in errors).
    pub fn from_table(table: &HullTable, path: &Path) -> Result<Self, HullError> {
        table.validate(path)?;
        let rows = &table.sections;
        let n = rows.len();
        let boundary = |i: usize| -> f64 {
            if i == 0 {
                table.hull.x_aft_m
            } else if i == n {
                table.hull.x_fwd_m
            } else {
                0.5 * (rows[i - 1].x + rows[i].x)
            }
        };
        let sections = rows
            .iter()
            .enumerate()
            .map(|(i, row)| Section::from_row(row, boundary(i + 1) - boundary(i)))
            .collect();
        Ok(Self {
            name: table.hull.name.clone(),
            lpp: table.hull.lpp_m,
            x_aft: table.hull.x_aft_m,
            x_fwd: table.hull.x_fwd_m,
            sections,
            profile: table.profile.clone(),
        })
    }

    /// Midship, the reference for drafts and trim: x = Lpp / 2 (m from AP).
    pub fn x_mid(&self) -> f64 {
        0.5 * self.lpp
    }

    /// Overall length of the hull, `x_fwd − x_aft` (m); the sections' `dx` sum to it.
    pub fn length(&self) -> f64 {
        self.x_fwd - self.x_aft
    }
}
