//! The crate's one fast, deterministic hasher for integer keys: the packed label keys of
//! the voxel pass, the packed edges, triangles and tetrahedra of the DRACO optimization
//! (`draco::optimize::hash`), the label-pair and -triple indices of `stem::image_target`. FxHash-style multiply-rotate over 64-bit words, with a final
//! xor-shift and multiply so the low bits the hash table indexes with depend on every
//! input bit. Map iteration order is never used for anything order-dependent.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// The multiplier of FxHash (rustc's hasher).
const SEED: u64 = 0x51_7c_c1_b7_27_22_0a_95;

/// Multiply-rotate hasher for integer keys; not for untrusted keys.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct LabelHasher {
    state: u64,
}

impl LabelHasher {
    fn add(&mut self, word: u64) {
        self.state = (self.state.rotate_left(5) ^ word).wrapping_mul(SEED);
    }
}

impl Hasher for LabelHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.add(u64::from_le_bytes(word));
        }
    }

    fn write_u32(&mut self, value: u32) {
        self.add(value as u64);
    }

    fn write_u64(&mut self, value: u64) {
        self.add(value);
    }

    fn write_u128(&mut self, value: u128) {
        self.add(value as u64);
        self.add((value >> 64) as u64);
    }

    fn write_usize(&mut self, value: usize) {
        self.add(value as u64);
    }

    fn finish(&self) -> u64 {
        // Fold the high half (which depends on every input bit) into the low half, then
        // multiply again so both the table index (low bits) and tag (high bits) mix.
        let s = self.state ^ (self.state >> 32);
        s.wrapping_mul(SEED).rotate_left(26)
    }
}

/// A `HashMap` with [`LabelHasher`].
pub(crate) type LabelMap<K, V> = HashMap<K, V, BuildHasherDefault<LabelHasher>>;

/// A `HashSet` with [`LabelHasher`].
pub(crate) type LabelSet<K> = HashSet<K, BuildHasherDefault<LabelHasher>>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_and_high_bits_depend_on_both_labels_of_a_pair() {
        let hash = |key: u64| {
            let mut h = LabelHasher::default();
            h.write_u64(key);
            h.finish()
        };
        for keys in [
            (0..256u64).map(|a| a << 44 | 7).collect::<Vec<_>>(),
            (0..256u64).map(|b| 7 << 32 | b << 12).collect(),
        ] {
            let low: std::collections::BTreeSet<u64> =
                keys.iter().map(|&k| hash(k) & 0xff).collect();
            let high: std::collections::BTreeSet<u64> =
                keys.iter().map(|&k| hash(k) >> 57).collect();
            assert!(low.len() > 128, "only {} of 256 buckets used", low.len());
            assert!(high.len() > 64, "only {} of 128 tags used", high.len());
        }
    }

    #[test]
    fn map_round_trips_u128_keys() {
        let mut map: LabelMap<u128, u32> = LabelMap::default();
        for i in 0..1000u128 {
            map.insert(i << 96 | i, i as u32);
        }
        assert_eq!(map.len(), 1000);
        assert_eq!(map.get(&(5u128 << 96 | 5)), Some(&5));
    }
}
