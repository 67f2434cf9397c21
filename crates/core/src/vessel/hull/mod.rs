//! The hull as a table of transverse sections derived from a mesh.
//!
//! This module owns the hull geometry, one file per concept: the STL reader ([`stl`]:
//! [`read_stl`]), the table's TOML format with its writer ([`table`]: [`HullTable`]), the
//! importer that slices a mesh into a section table ([`import`]: [`import_stl`], behind
//! `shipcast hull import`), and the hull the simulator uses with its per-section half-plane
//! clip called every time step ([`clip`]: [`Hull::load`], [`Section::submerged`]). It does not
//! own hydrostatics or equilibrium (`vessel::hydrostatics`), mass properties or forces.
//!
//! Coordinates are body coordinates in metres: x forward, measured from the aft perpendicular
//! (AP) in the table; y to port; z up, measured from the baseline. A section is the closed
//! outline of the hull in the plane x = const, stored as half-breadths (half the width of hull
//! at each height, which is max |y| wherever the section is convex across) at ascending
//! heights and mirrored to both sides; each section stands for the strip of hull
//! between the midpoints to its neighbours (the first and last strips reach the hull's ends), so
//! the strip widths `dx` sum to the hull length and `Σ A dx` is a midpoint-rule integral.

use std::path::PathBuf;

pub mod clip;
pub mod import;
pub mod stl;
pub mod table;

pub use clip::*;
pub use import::*;
pub use stl::*;
pub use table::*;

/// Most sections a table may hold (a cap against absurd input, far above any real table).
pub const MAX_SECTIONS: usize = 10_000;
/// Most heights one section may hold.
pub const MAX_LEVELS: usize = 10_000;

/// Everything that can go wrong reading meshes, importing, loading tables or computing
/// hydrostatics. Messages say what failed, where and why.
#[derive(Debug, thiserror::Error)]
pub enum HullError {
    /// A file could not be read or written.
    #[error("{what} {}: {source}", path.display())]
    Io {
        what: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An ASCII STL file is malformed at a line.
    #[error("mesh {}: line {line}: {what}", path.display())]
    StlSyntax {
        path: PathBuf,
        line: usize,
        what: String,
    },
    /// A mesh is unusable as a whole (not STL, truncated, empty, non-finite).
    #[error("mesh {}: {what}", path.display())]
    Mesh { path: PathBuf, what: String },
    /// The importer cannot slice the mesh with these options.
    #[error("importing {}: {what}", path.display())]
    Import { path: PathBuf, what: String },
    /// A hull table is not valid TOML of the expected shape.
    #[error("hull table {}: {source}", path.display())]
    Toml {
        path: PathBuf,
        #[source]
        source: toml::de::Error,
    },
    /// A hull table's header is invalid.
    #[error("hull table {}: {what}", path.display())]
    Table { path: PathBuf, what: String },
    /// One section of a hull table is invalid.
    #[error("hull table {}: section {index}: {field}: {what}", path.display())]
    Section {
        path: PathBuf,
        index: usize,
        field: &'static str,
        what: String,
    },
    /// Hydrostatics asked for something the hull cannot give (a draft off the hull, bad input).
    #[error("hydrostatics of {hull}: {what}")]
    Hydrostatics { hull: String, what: String },
    /// The equilibrium solver found no floating position.
    #[error("equilibrium of {hull}: {what}")]
    Equilibrium { hull: String, what: String },
}

#[cfg(test)]
mod tests;
