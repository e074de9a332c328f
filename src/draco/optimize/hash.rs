//! The packing of edges (`u64`), triangles and tetrahedra (`u128`) into integer keys, and
//! the maps and sets over them (the crate's one integer hasher, from
//! [`crate::analysis::hash`]). Map iteration order is never used for anything
//! order-dependent: callers sort the keys first.

/// Hash map and set of the crate's integer-key hasher ([`crate::analysis::hash`]).
pub(crate) use crate::analysis::hash::{LabelMap as FxMap, LabelSet as FxSet};

/// Packs a sorted edge.
pub(crate) fn edge_key(e: [u32; 2]) -> u64 {
    (u64::from(e[0]) << 32) | u64::from(e[1])
}

/// Unpacks [`edge_key`].
pub(crate) fn edge_from_key(k: u64) -> [u32; 2] {
    [(k >> 32) as u32, k as u32]
}

/// Packs a sorted triangle.
pub(crate) fn triangle_key(f: [u32; 3]) -> u128 {
    (u128::from(f[0]) << 64) | (u128::from(f[1]) << 32) | u128::from(f[2])
}

/// Unpacks [`triangle_key`].
pub(crate) fn triangle_from_key(k: u128) -> [u32; 3] {
    [(k >> 64) as u32, (k >> 32) as u32, k as u32]
}

/// Packs a sorted tetrahedron.
pub(crate) fn tet_key(t: [u32; 4]) -> u128 {
    (u128::from(t[0]) << 96)
        | (u128::from(t[1]) << 64)
        | (u128::from(t[2]) << 32)
        | u128::from(t[3])
}

/// Unpacks [`tet_key`].
pub(crate) fn tet_from_key(k: u128) -> [u32; 4] {
    [
        (k >> 96) as u32,
        (k >> 64) as u32,
        (k >> 32) as u32,
        k as u32,
    ]
}
