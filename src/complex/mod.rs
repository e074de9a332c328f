//! The incidence complex: elements of degree 0..3 with boundaries and co-boundaries and
//! per-element properties, used for the adjacency complex and the cell complex alike, and
//! the topological moves on simplicial complexes with their invariant checks.
