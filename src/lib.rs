//! # dracostem
//!
//! DRACO-STEM (Cerutti, Ali & Godin, Front. Plant Sci. 2017) in Rust, with a C ABI:
//! a segmented 3D cell-label image of plant tissue in, a non-manifold triangle mesh of the
//! cell walls out (every wall shared by exactly its two cells, every cell a closed surface,
//! explicit junction lines and corners), plus the paper's quality estimators.
//!
//! Data flow (see `ARCHITECTURE.md`):
//! [`image::LabelVolume`] → [`analysis::ImageAdjacency`] → adjacency complex
//! ([`geometry`] Delaunay, [`draco`] carving and optimization, layer aggregation) →
//! [`complex::CellComplex`] dual → [`mesh::TissueMesh`] → [`quality`] and [`io`].
//!
//! Units: every position is in micrometres; voxel (i, j, k) has its centre at
//! (i·vx, j·vy, k·vz), x varies fastest in memory.

#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod analysis;
pub mod capi;
pub mod complex;
pub mod draco;
pub mod error;
pub mod geometry;
pub mod image;
pub mod io;
pub mod mesh;
pub mod progress;
pub mod quality;
pub mod rng;
pub mod stem;

pub use error::{Error, ErrorKind, Result};
