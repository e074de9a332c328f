//! A fast, deterministic hasher for integer keys (edges packed in `u64`, triangles and
//! tetrahedra packed in `u128`) and the packing helpers. Map iteration order is never
//! used for anything order-dependent: callers sort the keys first.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// Multiplicative hasher in the style of rustc's FxHash.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct FxHasher(u64);

const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

impl FxHasher {
    #[inline]
    fn add(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(SEED);
    }
}

impl Hasher for FxHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut buf = [0u8; 8];
            buf[..chunk.len()].copy_from_slice(chunk);
            self.add(u64::from_le_bytes(buf));
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.add(u64::from(i));
    }
    fn write_u64(&mut self, i: u64) {
        self.add(i);
    }
    fn write_u128(&mut self, i: u128) {
        self.add(i as u64);
        self.add((i >> 64) as u64);
    }
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

/// Hash map with [`FxHasher`].
pub(crate) type FxMap<K, V> = HashMap<K, V, BuildHasherDefault<FxHasher>>;
/// Hash set with [`FxHasher`].
pub(crate) type FxSet<K> = HashSet<K, BuildHasherDefault<FxHasher>>;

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
