//! The importer behind `shipcast hull import`: slices a mesh at equally spaced stations into a
//! section table ([`import_stl`], [`ImportOptions`]).

use std::fmt::Write as _;
use std::path::Path;

use sha2::{Digest, Sha256};

use super::*;

/// Options of [`import_stl`] (`shipcast hull import`). The defaults describe the project's
/// reference hull, the DTMB 5415 mesh in `../shared/data/hulls/`.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    /// Number of stations (`--stations`, default 41), at least 2.
    pub stations: usize,
    /// Heights per section (`--levels M`): `None` (default) takes the heights of the section
    /// outline's own vertices, which reproduces the sliced triangulation exactly (linear
    /// between them); `Some(M)` resamples at M uniform heights from the section's lowest to
    /// its highest point (M ≥ 2; 30 levels lose 0.4 % of the 5415's volume at the bilge).
    pub levels: Option<usize>,
    /// Clustering of stations toward the hull's ends (`--end-clustering`, default 0), in
    /// [0, 1): stations sit at `x_aft + L·s((i + ½)/N)`, `s(ξ) = ξ − c·sin(2πξ)/(2π)`, so the
    /// end spacing is `(1 − c)` and the midship spacing `(1 + c)` times the mean. The
    /// simulator needs equally spaced stations (its strip sea rotates each wave component's
    /// phase by one complex factor per station), so the default is 0.
    pub end_clustering: f64,
    /// Spacing (m) of the heights of the longitudinal profile `[profile]` (the hull's aft and
    /// forward ends at each height, for the waterline length; `--profile-step`, default 0.1).
    pub profile_step_m: f64,
    /// Mesh x of the aft perpendicular (m, `--x-ap`, default 0.0).
    pub x_ap_mesh_m: f64,
    /// Length between perpendiculars (m, `--lpp`, default 142.0).
    pub lpp_m: f64,
    /// Hull name (`--name`, default "DTMB 5415").
    pub name: String,
    /// Provenance sentence (`--provenance`, default the shared data README's sentence).
    pub provenance: String,
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self {
            stations: 81,
            levels: None,
            end_clustering: 0.0,
            profile_step_m: 0.1,
            x_ap_mesh_m: 0.0,
            lpp_m: 142.0,
            name: "DTMB 5415".into(),
            provenance: "DTMB 5415 bare hull, NavalToolbox/navaltoolbox-lib test data".into(),
        }
    }
}

impl ImportOptions {
    /// The `shipcast hull import` command line for these options: the source, `--out`, and
    /// a flag for every option that differs from its default.
    pub fn command_line(&self, src: &str, out: &str) -> String {
        let d = Self::default();
        let mut c = format!("shipcast hull import {src} --out {out}");
        if self.stations != d.stations {
            let _ = write!(c, " --stations {}", self.stations);
        }
        if let Some(levels) = self.levels {
            let _ = write!(c, " --levels {levels}");
        }
        if self.end_clustering != d.end_clustering {
            let _ = write!(c, " --end-clustering {}", self.end_clustering);
        }
        if self.profile_step_m != d.profile_step_m {
            let _ = write!(c, " --profile-step {}", self.profile_step_m);
        }
        if self.x_ap_mesh_m != d.x_ap_mesh_m {
            let _ = write!(c, " --x-ap {}", self.x_ap_mesh_m);
        }
        if self.lpp_m != d.lpp_m {
            let _ = write!(c, " --lpp {}", self.lpp_m);
        }
        if self.name != d.name {
            let _ = write!(c, " --name {:?}", self.name);
        }
        if self.provenance != d.provenance {
            let _ = write!(c, " --provenance {:?}", self.provenance);
        }
        c
    }

    fn check(&self, path: &Path) -> Result<(), HullError> {
        let err = |what: String| HullError::Import {
            path: path.to_path_buf(),
            what,
        };
        if !(2..=MAX_SECTIONS).contains(&self.stations) {
            return Err(err(format!(
                "stations must be 2 ..= {MAX_SECTIONS}, is {}",
                self.stations
            )));
        }
        if let Some(levels) = self.levels
            && !(2..=MAX_LEVELS / 2).contains(&levels)
        {
            return Err(err(format!(
                "levels must be 2 ..= {}, is {levels}",
                MAX_LEVELS / 2
            )));
        }
        if !(0.0..1.0).contains(&self.end_clustering) {
            return Err(err(format!(
                "end clustering must be in [0, 1), is {}",
                self.end_clustering
            )));
        }
        if !(self.profile_step_m.is_finite() && self.profile_step_m >= 1e-3) {
            return Err(err(format!(
                "profile step must be at least 1 mm, is {} m",
                self.profile_step_m
            )));
        }
        if !self.x_ap_mesh_m.is_finite() {
            return Err(err(format!(
                "x of the AP must be finite, is {}",
                self.x_ap_mesh_m
            )));
        }
        if !(self.lpp_m.is_finite() && self.lpp_m > 0.0) {
            return Err(err(format!(
                "Lpp must be finite and positive, is {}",
                self.lpp_m
            )));
        }
        Ok(())
    }
}

/// Station positions in mesh x for `n` stations over `[x0, x1]` with end clustering `c`.
pub(super) fn station_positions(x0: f64, x1: f64, n: usize, c: f64) -> impl Iterator<Item = f64> {
    let tau = std::f64::consts::TAU;
    (0..n).map(move |i| {
        let xi = (i as f64 + 0.5) / n as f64;
        x0 + (x1 - x0) * (xi - c * (tau * xi).sin() / tau)
    })
}

/// Intersection segments `[y0, z0, y1, z1]` of the mesh with the plane `x = xs` (into `out`).
pub(super) fn slice_mesh(mesh: &Mesh, xs: f64, out: &mut Vec<[f64; 4]>) {
    out.clear();
    for tri in &mesh.triangles {
        let d = [tri[0][0] - xs, tri[1][0] - xs, tri[2][0] - xs];
        let pos = [d[0] >= 0.0, d[1] >= 0.0, d[2] >= 0.0];
        if pos[0] == pos[1] && pos[1] == pos[2] {
            continue;
        }
        let mut pts = [[0.0; 2]; 2];
        let mut n = 0;
        for (i, j) in [(0, 1), (1, 2), (2, 0)] {
            if pos[i] != pos[j] && n < 2 {
                let t = d[i] / (d[i] - d[j]);
                let p = lerp3(tri[i], tri[j], t);
                pts[n] = [p[1], p[2]];
                n += 1;
            }
        }
        if n == 2 {
            out.push([pts[0][0], pts[0][1], pts[1][0], pts[1][1]]);
        }
    }
}

/// Where the outline segments cross height `z`: the largest y on the port side (y ≥ 0) and
/// the largest −y on the starboard side (y ≤ 0), each `None` if no crossing lies there.
pub(super) fn extent_at(segments: &[[f64; 4]], z: f64) -> (Option<f64>, Option<f64>) {
    let mut port: Option<f64> = None;
    let mut stbd: Option<f64> = None;
    let mut add = |y: f64| {
        if y >= 0.0 {
            port = Some(port.map_or(y, |p| p.max(y)));
        }
        if y <= 0.0 {
            stbd = Some(stbd.map_or(-y, |s| s.max(-y)));
        }
    };
    for &[y0, z0, y1, z1] in segments {
        if z < z0.min(z1) || z > z0.max(z1) {
            continue;
        }
        if z1 == z0 {
            add(y0);
            add(y1);
        } else {
            add(y0 + (z - z0) / (z1 - z0) * (y1 - y0));
        }
    }
    (port, stbd)
}

/// Half the total width of the section's inside along the line at height `z` (even-odd rule
/// over the outline's crossings, each segment half-open so a vertex counts once: open at its
/// upper end, or at its lower end for the section's top height, so that a flat top still
/// meets its sides); `None` if the crossings do not pair up. `ys` is scratch space.
pub(super) fn inside_half_width(
    segments: &[[f64; 4]],
    z: f64,
    top: bool,
    ys: &mut Vec<f64>,
) -> Option<f64> {
    ys.clear();
    for &[y0, z0, y1, z1] in segments {
        let (lo, hi) = if z0 < z1 { (z0, z1) } else { (z1, z0) };
        let crosses = if top {
            lo < z && z <= hi
        } else {
            lo <= z && z < hi
        };
        if crosses && z0 != z1 {
            ys.push(y0 + (z - z0) / (z1 - z0) * (y1 - y0));
        }
    }
    if ys.len() % 2 == 1 {
        return None;
    }
    ys.sort_by(f64::total_cmp);
    Some(ys.chunks_exact(2).map(|p| p[1] - p[0]).sum::<f64>() / 2.0)
}

/// Imports an STL hull into a section table (the library side of `shipcast hull import`).
///
/// Slices the mesh at `options.stations` planes x = const (clustered toward the ends). Each
/// section's outline is sampled at its own vertex heights (or at `options.levels` uniform
/// heights); the half-breadth at a height is half the width of hull along the line there
/// (which keeps each section's area exact under a notch such as the mesh's V-shaped deck,
/// where the largest |y| would fill the notch), or the largest |y| where the outline crosses
/// the line if the crossings do not pair up.
/// Where the outline crosses nothing between two heights (a gap, e.g. between a sonar dome
/// and the bow above it) zero half-breadths 0.1 mm inside the gap keep it empty. The
/// longitudinal profile (the hull's x extent at heights `options.profile_step_m` apart, from
/// horizontal slices) goes into `[profile]`. `src_display` is the source path as the user
/// wrote it and `out_display` the output path, both recorded in the table's header.
pub fn import_stl(
    src: &Path,
    src_display: &str,
    out_display: &str,
    options: &ImportOptions,
) -> Result<HullTable, HullError> {
    options.check(src)?;
    let bytes = std::fs::read(src).map_err(|source| HullError::Io {
        what: "reading mesh",
        path: src.to_path_buf(),
        source,
    })?;
    let mesh = parse_stl(&bytes, src)?;
    let sha256 = Sha256::digest(&bytes)
        .iter()
        .fold(String::new(), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        });
    let (lo, hi) = mesh.bounds();
    if hi[0] - lo[0] <= 0.0 || hi[2] - lo[2] <= 0.0 {
        return Err(HullError::Import {
            path: src.to_path_buf(),
            what: "the mesh has no length along x or no height along z".into(),
        });
    }
    let mut segments = Vec::new();
    let mut sections = Vec::with_capacity(options.stations);
    let mut max_asymmetry: f64 = 0.0;
    let mut ys = Vec::new();
    for (i, xs) in
        station_positions(lo[0], hi[0], options.stations, options.end_clustering).enumerate()
    {
        // The station on the 0.1 mm grid of the table (table x = mesh x − x of the AP).
        let x = round4(xs - options.x_ap_mesh_m);
        let xs = x + options.x_ap_mesh_m;
        slice_mesh(&mesh, xs, &mut segments);
        let (zmin, zmax) = segments
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s[1]).min(s[3]), b.max(s[1]).max(s[3]))
            });
        if segments.is_empty() || zmax - zmin < 1e-3 {
            return Err(HullError::Import {
                path: src.to_path_buf(),
                what: format!(
                    "station {i} at mesh x = {xs:.4} m: the section has no height \
                     (is the mesh closed?)"
                ),
            });
        }
        // Heights on the 0.1 mm grid the file is written with, the ends rounded inward so
        // that both still meet the outline.
        let (zlo, zhi) = ((zmin * 1e4).ceil() / 1e4, (zmax * 1e4).floor() / 1e4);
        let mut z: Vec<f64> = match options.levels {
            Some(m) => (0..m)
                .map(|j| round4(zlo + (zhi - zlo) * j as f64 / (m - 1) as f64))
                .collect(),
            None => segments
                .iter()
                .flat_map(|s| [s[1], s[3]])
                .map(|v| round4(v).clamp(zlo, zhi))
                .chain([zlo, zhi])
                .collect(),
        };
        z.sort_by(f64::total_cmp);
        z.dedup_by(|a, b| (*a - *b).abs() < 1e-3);
        if let Some(last) = z.last_mut() {
            *last = zhi;
        }
        let mut half_breadth = Vec::with_capacity(z.len());
        for &zl in &z {
            let (port, stbd) = extent_at(&segments, zl);
            if let (Some(p), Some(s)) = (port, stbd) {
                max_asymmetry = max_asymmetry.max((p - s).abs());
            }
            let envelope = port.unwrap_or(0.0).max(stbd.unwrap_or(0.0));
            let hb = inside_half_width(&segments, zl, zl >= zhi, &mut ys).unwrap_or(envelope);
            half_breadth.push(round4(hb));
        }
        // Keep gaps empty: zero half-breadths just inside every interval the outline misses.
        let (mut zg, mut hg) = (Vec::with_capacity(z.len()), Vec::with_capacity(z.len()));
        for j in 0..z.len() {
            zg.push(z[j]);
            hg.push(half_breadth[j]);
            if j + 1 < z.len() && z[j + 1] - z[j] > 3e-4 {
                let mid = 0.5 * (z[j] + z[j + 1]);
                if extent_at(&segments, mid) == (None, None) {
                    zg.extend([round4(z[j] + 1e-4), round4(z[j + 1] - 1e-4)]);
                    hg.extend([0.0, 0.0]);
                }
            }
        }
        sections.push(SectionRow {
            x,
            z: zg,
            half_breadth: hg,
        });
    }
    let profile = profile_of(&mesh, lo[2], hi[2], options, src)?;
    let table = HullTable {
        hull: HullHeader {
            name: options.name.clone(),
            lpp_m: options.lpp_m,
            x_aft_m: round4(lo[0] - options.x_ap_mesh_m),
            x_fwd_m: round4(hi[0] - options.x_ap_mesh_m),
        },
        source: Some(SourceInfo {
            path: src_display.to_owned(),
            provenance: options.provenance.clone(),
            sha256,
            triangles: mesh.triangles.len(),
        }),
        import: Some(ImportInfo {
            command: options.command_line(src_display, out_display),
            stations: options.stations,
            levels: options.levels,
            end_clustering: options.end_clustering,
            profile_step_m: options.profile_step_m,
            x_ap_mesh_m: options.x_ap_mesh_m,
            max_asymmetry_m: (max_asymmetry * 1e9).round() / 1e9,
        }),
        profile: Some(profile),
        sections,
    };
    table.validate(src)?;
    Ok(table)
}

/// The hull's x extent (table coordinates) at heights `profile_step_m` apart, from slices of
/// the mesh by planes z = const.
pub(super) fn profile_of(
    mesh: &Mesh,
    zmin: f64,
    zmax: f64,
    options: &ImportOptions,
    src: &Path,
) -> Result<Profile, HullError> {
    let step = options.profile_step_m;
    let count = ((zmax - zmin) / step).floor() as usize;
    if count > MAX_LEVELS {
        return Err(HullError::Import {
            path: src.to_path_buf(),
            what: format!("profile step {step} m gives more than {MAX_LEVELS} heights"),
        });
    }
    let (zlo, zhi) = ((zmin * 1e4).ceil() / 1e4, (zmax * 1e4).floor() / 1e4);
    let mut profile = Profile {
        z: Vec::new(),
        x_aft: Vec::new(),
        x_fwd: Vec::new(),
    };
    for k in 0..=count + 1 {
        let zk = round4(zmin + k as f64 * step).clamp(zlo, zhi);
        if profile.z.last().is_some_and(|&l| zk - l < 1e-3) {
            continue;
        }
        let (mut xa, mut xf) = (f64::INFINITY, f64::NEG_INFINITY);
        for tri in &mesh.triangles {
            let d = [tri[0][2] - zk, tri[1][2] - zk, tri[2][2] - zk];
            let pos = [d[0] >= 0.0, d[1] >= 0.0, d[2] >= 0.0];
            for (i, j) in [(0, 1), (1, 2), (2, 0)] {
                if pos[i] != pos[j] {
                    let x = tri[i][0] + d[i] / (d[i] - d[j]) * (tri[j][0] - tri[i][0]);
                    xa = xa.min(x);
                    xf = xf.max(x);
                }
            }
        }
        if xa <= xf {
            profile.z.push(zk);
            profile.x_aft.push(round4(xa - options.x_ap_mesh_m));
            profile.x_fwd.push(round4(xf - options.x_ap_mesh_m));
        }
    }
    Ok(profile)
}

/// Imports `src` and writes the table to `out` (what `shipcast hull import SRC --out OUT`
/// does); returns the table. Paths are recorded as given.
pub fn import_stl_to_file(
    src: &Path,
    out: &Path,
    options: &ImportOptions,
) -> Result<HullTable, HullError> {
    let table = import_stl(src, &src.to_string_lossy(), &out.to_string_lossy(), options)?;
    table.write(out)?;
    Ok(table)
}
