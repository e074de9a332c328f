//! Exact geometric predicates, the 3D Delaunay tetrahedrization, the 3D convex hull and
//! small vector helpers.

pub mod delaunay;
pub mod hull;
pub mod predicates;
pub mod vec;
