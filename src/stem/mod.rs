//! STEM: the enhancement of a tissue mesh for finite elements (paper §2.3.3) — the mesh
//! made regular (remeshing to a target edge length, flips towards valence 6), faithful to
//! the image (forces pulling the walls, junction lines and corners to the image's), and
//! embedded (no two triangles intersect, every move checked with exact predicates).

pub mod enhance;
pub mod flip;
pub mod forces;
pub mod guard;
pub mod image_target;
pub mod optimize;
pub mod remesh;
pub mod skeleton;
pub mod split;
pub mod surface;
pub mod untangle;

pub use enhance::{StemImage, StemOptions, StemReport, enhance, enhance_observed};
