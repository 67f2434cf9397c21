//! The STL reader: ASCII and binary triangle meshes ([`Mesh`], [`read_stl`]) and the
//! submerged part of a mesh, the reference the section table is checked against.

use std::path::Path;

use super::*;

/// A triangle mesh in metres (the coordinates as the file has them).
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Triangles, each three vertices `[x, y, z]`. Facet normals of the file are ignored.
    pub triangles: Vec<[[f64; 3]; 3]>,
}

impl Mesh {
    /// Lower and upper corners of the bounding box.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in self.triangles.iter().flatten() {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        (lo, hi)
    }

    /// Volume, centroid and wetted area of the part of a closed, outward-oriented mesh below
    /// the horizontal plane `z = z_water`, exact for the triangulation (divergence theorem with
    /// fields that vanish on the waterplane or are parallel to it: `(0, 0, z − z_w)` for the
    /// volume, `(x²/2, 0, 0)` and `(0, 0, (z² − z_w²)/2)` for the moments). An independent
    /// check of the section table, not used by the simulator.
    pub fn submerged(&self, z_water: f64) -> MeshSubmerged {
        let mut volume = 0.0;
        let mut area = 0.0;
        let (mut mx, mut mz) = (0.0, 0.0);
        let (mut awp, mut i_t) = (0.0, 0.0);
        let mut poly = [[0.0; 3]; 4];
        for tri in &self.triangles {
            // The waterline across this triangle, oriented counter-clockwise seen from above
            // (outward normal on its right): Green's theorem gives the waterplane's area
            // −∮ y dx and its second moment about the centreline −∮ y³/3 dx.
            let mut cut = [[0.0; 3]; 2];
            let mut k = 0;
            for (i, j) in [(0, 1), (1, 2), (2, 0)] {
                let (di, dj) = (tri[i][2] - z_water, tri[j][2] - z_water);
                if (di >= 0.0) != (dj >= 0.0) && k < 2 {
                    cut[k] = lerp3(tri[i], tri[j], di / (di - dj));
                    k += 1;
                }
            }
            if k == 2 {
                let n = normal(tri);
                let d = [cut[1][0] - cut[0][0], cut[1][1] - cut[0][1]];
                let (p, q) = if d[0] * n[1] - d[1] * n[0] < 0.0 {
                    (cut[0], cut[1])
                } else {
                    (cut[1], cut[0])
                };
                let dx = q[0] - p[0];
                awp -= 0.5 * (p[1] + q[1]) * dx;
                i_t -= dx * (p[1].powi(3) + p[1] * p[1] * q[1] + p[1] * q[1] * q[1] + q[1].powi(3))
                    / 12.0;
            }
            // Clip the triangle to z <= z_water (at most four vertices).
            let mut n = 0;
            for i in 0..3 {
                let s = tri[(i + 2) % 3];
                let e = tri[i];
                let (ds, de) = (s[2] - z_water, e[2] - z_water);
                if de <= 0.0 {
                    if ds > 0.0 {
                        poly[n] = lerp3(s, e, ds / (ds - de));
                        n += 1;
                    }
                    poly[n] = e;
                    n += 1;
                } else if ds <= 0.0 {
                    poly[n] = lerp3(s, e, ds / (ds - de));
                    n += 1;
                }
            }
            for i in 1..n.saturating_sub(1) {
                let (a, b, c) = (poly[0], poly[i], poly[i + 1]);
                let cr = normal(&[a, b, c]);
                // Mean of a coordinate and of its square over the triangle.
                let mean = |k: usize| (a[k] + b[k] + c[k]) / 3.0;
                let mean_sq = |k: usize| {
                    (a[k] * a[k]
                        + b[k] * b[k]
                        + c[k] * c[k]
                        + a[k] * b[k]
                        + b[k] * c[k]
                        + c[k] * a[k])
                        / 6.0
                };
                volume += (mean(2) - z_water) * 0.5 * cr[2];
                mx += 0.5 * mean_sq(0) * 0.5 * cr[0];
                mz += 0.5 * (mean_sq(2) - z_water * z_water) * 0.5 * cr[2];
                area += 0.5 * (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
            }
        }
        MeshSubmerged {
            volume,
            x: if volume > 0.0 { mx / volume } else { 0.0 },
            z: if volume > 0.0 { mz / volume } else { 0.0 },
            wetted_area: area,
            waterplane_area: awp,
            waterplane_i_t: i_t,
        }
    }
}

/// Twice the area-weighted normal of a triangle, `(b − a) × (c − a)`.
pub(super) fn normal(t: &[[f64; 3]; 3]) -> [f64; 3] {
    let (a, b, c) = (t[0], t[1], t[2]);
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    [
        u[1] * w[2] - u[2] * w[1],
        u[2] * w[0] - u[0] * w[2],
        u[0] * w[1] - u[1] * w[0],
    ]
}

/// What [`Mesh::submerged`] measures below a horizontal waterplane (mesh coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshSubmerged {
    /// Volume (m³).
    pub volume: f64,
    /// Centroid x (m).
    pub x: f64,
    /// Centroid z (m).
    pub z: f64,
    /// Area of the surface below the waterplane (m²), an immersed transom included.
    pub wetted_area: f64,
    /// Waterplane area (m²).
    pub waterplane_area: f64,
    /// Second moment of the waterplane about the line y = 0 (m⁴).
    pub waterplane_i_t: f64,
}

pub(super) fn lerp3(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [
        a[0] + t * (b[0] - a[0]),
        a[1] + t * (b[1] - a[1]),
        a[2] + t * (b[2] - a[2]),
    ]
}

/// Reads an STL file (ASCII or binary) from disk. See [`parse_stl`].
pub fn read_stl(path: &Path) -> Result<Mesh, HullError> {
    let bytes = std::fs::read(path).map_err(|source| HullError::Io {
        what: "reading mesh",
        path: path.to_path_buf(),
        source,
    })?;
    parse_stl(&bytes, path)
}

/// Parses STL bytes; `path` only names the source in errors.
///
/// A file that starts with `solid` is read as ASCII; if that fails and its size is exactly
/// `84 + 50·n` for the triangle count `n` in its header, it is read as binary (some binary
/// files start with `solid` too). Every vertex must be finite; at least one triangle.
pub fn parse_stl(bytes: &[u8], path: &Path) -> Result<Mesh, HullError> {
    let binary_size_matches = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        84 + 50 * n == bytes.len() as u64
    };
    let starts_solid = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .is_some_and(|i| bytes[i..].starts_with(b"solid"));
    if starts_solid {
        match parse_ascii_stl(bytes, path) {
            Ok(mesh) => Ok(mesh),
            Err(e) if binary_size_matches => parse_binary_stl(bytes, path).map_err(|_| e),
            Err(e) => Err(e),
        }
    } else if binary_size_matches {
        parse_binary_stl(bytes, path)
    } else {
        Err(HullError::Mesh {
            path: path.to_path_buf(),
            what: format!(
                "not an STL file: no 'solid' at the start (ASCII) and the size {} bytes is not \
                 84 + 50 × the triangle count of a binary header",
                bytes.len()
            ),
        })
    }
}

pub(super) fn parse_binary_stl(bytes: &[u8], path: &Path) -> Result<Mesh, HullError> {
    let err = |what: String| HullError::Mesh {
        path: path.to_path_buf(),
        what,
    };
    if bytes.len() < 84 {
        return Err(err(format!(
            "binary STL shorter than its 84-byte header ({} bytes)",
            bytes.len()
        )));
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    if bytes.len() as u64 != 84 + 50 * n as u64 {
        return Err(err(format!(
            "binary STL of {n} triangles must be {} bytes, is {}",
            84 + 50 * n as u64,
            bytes.len()
        )));
    }
    let mut triangles = Vec::with_capacity(n);
    for (i, rec) in bytes[84..].chunks_exact(50).enumerate() {
        let mut tri = [[0.0; 3]; 3];
        for (v, vertex) in tri.iter_mut().enumerate() {
            for (k, c) in vertex.iter_mut().enumerate() {
                let o = 12 + 12 * v + 4 * k;
                let x = f32::from_le_bytes([rec[o], rec[o + 1], rec[o + 2], rec[o + 3]]);
                if !x.is_finite() {
                    return Err(err(format!(
                        "triangle {i}: vertex {v}: coordinate {k} is not finite ({x})"
                    )));
                }
                *c = f64::from(x);
            }
        }
        triangles.push(tri);
    }
    if triangles.is_empty() {
        return Err(err("binary STL holds no triangle".into()));
    }
    Ok(Mesh { triangles })
}

pub(super) fn parse_ascii_stl(bytes: &[u8], path: &Path) -> Result<Mesh, HullError> {
    let text = std::str::from_utf8(bytes).map_err(|e| HullError::Mesh {
        path: path.to_path_buf(),
        what: format!("ASCII STL is not UTF-8 text (at byte {})", e.valid_up_to()),
    })?;
    let syntax = |line: usize, what: String| HullError::StlSyntax {
        path: path.to_path_buf(),
        line,
        what,
    };
    #[derive(PartialEq)]
    enum State {
        Top,
        Solid,
        Facet,
        Loop(usize),
        EndLoop,
    }
    let mut state = State::Top;
    let mut triangles = Vec::new();
    let mut tri = [[0.0; 3]; 3];
    let mut last_line = 0;
    for (i, line) in text.lines().enumerate() {
        let lineno = i + 1;
        last_line = lineno;
        let mut words = line.split_whitespace();
        let Some(word) = words.next() else { continue };
        let expected = match state {
            State::Top => "'solid'",
            State::Solid => "'facet normal nx ny nz' or 'endsolid'",
            State::Facet => "'outer loop'",
            State::Loop(_) => "'vertex x y z'",
            State::EndLoop => "'endloop' or 'endfacet'",
        };
        let unexpected = || {
            syntax(
                lineno,
                format!("expected {expected}, found '{}'", line.trim()),
            )
        };
        match (&state, word) {
            (State::Top, "solid") => state = State::Solid,
            (State::Solid, "endsolid") => state = State::Top,
            (State::Solid, "facet") => {
                if words.next() != Some("normal") {
                    return Err(unexpected());
                }
                parse_three(&mut words, lineno, "normal", &syntax)?;
                state = State::Facet;
            }
            (State::Facet, "outer") => {
                if words.next() != Some("loop") || words.next().is_some() {
                    return Err(unexpected());
                }
                state = State::Loop(0);
            }
            (State::Loop(k), "vertex") => {
                let k = *k;
                tri[k] = parse_three(&mut words, lineno, "vertex", &syntax)?;
                state = if k == 2 {
                    State::EndLoop
                } else {
                    State::Loop(k + 1)
                };
            }
            (State::EndLoop, "endloop") => {}
            (State::EndLoop, "endfacet") => {
                triangles.push(tri);
                state = State::Solid;
            }
            _ => return Err(unexpected()),
        }
    }
    if state != State::Top {
        return Err(syntax(
            last_line,
            "file ends inside a solid (missing 'endsolid' or a truncated facet)".into(),
        ));
    }
    if triangles.is_empty() {
        return Err(HullError::Mesh {
            path: path.to_path_buf(),
            what: "ASCII STL holds no facet".into(),
        });
    }
    Ok(Mesh { triangles })
}

pub(super) fn parse_three<'a>(
    words: &mut impl Iterator<Item = &'a str>,
    line: usize,
    what: &str,
    syntax: &impl Fn(usize, String) -> HullError,
) -> Result<[f64; 3], HullError> {
    let mut out = [0.0; 3];
    for (k, c) in out.iter_mut().enumerate() {
        let axis = ["x", "y", "z"][k];
        let w = words
            .next()
            .ok_or_else(|| syntax(line, format!("{what} has no {axis} coordinate")))?;
        let v: f64 = w
            .parse()
            .map_err(|_| syntax(line, format!("{what} {axis} is not a number: '{w}'")))?;
        if !v.is_finite() {
            return Err(syntax(line, format!("{what} {axis} is not finite: '{w}'")));
        }
        *c = v;
    }
    if let Some(extra) = words.next() {
        return Err(syntax(
            line,
            format!("{what} has more than three coordinates: '{extra}'"),
        ));
    }
    Ok(out)
}
