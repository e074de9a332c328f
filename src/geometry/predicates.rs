//! Exact geometric predicates: thin wrappers over the `robust` crate (Shewchuk's adaptive
//! precision predicates) with the library's sign conventions.
//!
//! Conventions (all consistent with [`super::vec::tetra_signed_volume`]):
//! - [`orient3d`]`(a, b, c, d) > 0` iff `d` lies on the positive side of the oriented plane
//!   `abc` (the side `(b − a) × (c − a)` points to), i.e. iff `(a, b, c, d)` is a positively
//!   oriented tetrahedron (`tetra_signed_volume(a, b, c, d) > 0`).
//! - [`insphere`]`(a, b, c, d, e) > 0` iff `e` lies strictly inside the sphere through
//!   `a, b, c, d` when `(a, b, c, d)` is positively oriented (the sign flips with the
//!   orientation of `abcd`).
//! - [`orient2d`]`(a, b, c) > 0` iff `a, b, c` are counterclockwise in the xy plane
//!   (the z coordinates are ignored).
//!
//! The sign of each result is exact (no epsilon); the magnitude is only an approximation of
//! the determinant. Coordinates must be finite and small enough for the determinants not to
//! overflow (|x| < 1e60 is safe).

use super::vec::Vec3;
use robust::{Coord, Coord3D};

fn coord3(p: Vec3) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

fn coord2(p: Vec3) -> Coord<f64> {
    Coord { x: p[0], y: p[1] }
}

/// Orientation of `a, b, c` projected on the xy plane: positive when counterclockwise,
/// negative when clockwise, zero when collinear. Exact sign.
pub fn orient2d(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    robust::orient2d(coord2(a), coord2(b), coord2(c))
}

/// Orientation of tetrahedron `abcd`: positive when `d` is on the positive side of the
/// oriented plane `abc` (same sign as `tetra_signed_volume(a, b, c, d)`), negative on the
/// other side, zero when the four points are coplanar. Exact sign.
pub fn orient3d(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> f64 {
    // Shewchuk's orient3d is positive when d is *below* abc (abc counterclockwise seen from
    // above), the opposite of our convention.
    -robust::orient3d(coord3(a), coord3(b), coord3(c), coord3(d))
}

/// In-sphere test: for a positively oriented `abcd` ([`orient3d`]` > 0`), positive when `e` is
/// strictly inside the circumsphere, negative outside, zero on it. The sign is reversed for
/// a negatively oriented `abcd`. Exact sign.
pub fn insphere(a: Vec3, b: Vec3, c: Vec3, d: Vec3, e: Vec3) -> f64 {
    // Shewchuk's insphere is positive inside for *his* positive orientation, which is our
    // negative one.
    -robust::insphere(coord3(a), coord3(b), coord3(c), coord3(d), coord3(e))
}

#[cfg(test)]
mod tests {
    use super::super::vec::tetra_signed_volume;
    use super::*;

    const O: Vec3 = [0.0, 0.0, 0.0];
    const X: Vec3 = [1.0, 0.0, 0.0];
    const Y: Vec3 = [0.0, 1.0, 0.0];
    const Z: Vec3 = [0.0, 0.0, 1.0];

    #[test]
    fn orient3d_sign_matches_signed_volume() {
        assert!(tetra_signed_volume(O, X, Y, Z) > 0.0);
        assert!(orient3d(O, X, Y, Z) > 0.0);
        assert!(orient3d(O, Y, X, Z) < 0.0);
        assert!(orient3d(O, X, Y, [0.3, 0.3, -1.0]) < 0.0);
        assert_eq!(orient3d(O, X, Y, [5.0, -3.0, 0.0]), 0.0);
    }

    #[test]
    fn orient2d_counterclockwise_is_positive() {
        assert!(orient2d(O, X, Y) > 0.0);
        assert!(orient2d(O, Y, X) < 0.0);
        assert_eq!(orient2d(O, X, [2.0, 0.0, 7.0]), 0.0);
    }

    #[test]
    fn insphere_positive_inside_for_positive_tetra() {
        // Circumsphere of O, X, Y, Z: centre (0.5, 0.5, 0.5), radius sqrt(3)/2.
        assert!(insphere(O, X, Y, Z, [0.5, 0.5, 0.5]) > 0.0);
        assert!(insphere(O, X, Y, Z, [2.0, 2.0, 2.0]) < 0.0);
        assert_eq!(insphere(O, X, Y, Z, [1.0, 1.0, 1.0]), 0.0);
        // Reversed orientation reverses the sign.
        assert!(insphere(O, Y, X, Z, [0.5, 0.5, 0.5]) < 0.0);
    }

    /// Kettner et al., "Classroom examples of robustness problems in geometric
    /// computations": p = (0.5 + i·u, 0.5 + j·u) against the line y = x through (12, 12)
    /// and (24, 24), u = 2^-53. The exact orientation is sign(j − i).
    fn kettner_point(i: i32, j: i32) -> Vec3 {
        let u = f64::EPSILON / 2.0;
        [0.5 + i as f64 * u, 0.5 + j as f64 * u, 0.0]
    }

    #[test]
    fn near_degenerate_orient2d_is_exact_where_naive_fails() {
        let (q, r) = ([12.0, 12.0, 0.0], [24.0, 24.0, 0.0]);
        let mut naive_wrong = 0;
        for i in 0..32 {
            for j in 0..32 {
                let p = kettner_point(i, j);
                let exact = (j - i).signum() as f64;
                assert_eq!(orient2d(p, q, r).signum() * exact.abs(), exact, "{i} {j}");
                if exact == 0.0 {
                    assert_eq!(orient2d(p, q, r), 0.0);
                }
                let naive = (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
                if (naive > 0.0) != (exact > 0.0) || (naive == 0.0) != (exact == 0.0) {
                    naive_wrong += 1;
                }
            }
        }
        assert!(
            naive_wrong > 0,
            "the example must defeat the naive determinant"
        );
    }

    #[test]
    fn near_degenerate_orient3d_is_exact_where_naive_fails() {
        // The vertical plane x = y through a, b, c; points p just off it.
        let (a, b, c) = ([12.0, 12.0, 0.0], [24.0, 24.0, 0.0], [24.0, 24.0, 1.0]);
        assert!(orient3d(a, b, c, [0.0, 1.0, 0.0]) < 0.0);
        let mut naive_wrong = 0;
        for i in 0..32 {
            for j in 0..32 {
                let p = kettner_point(i, j);
                let exact = -((j - i).signum() as f64);
                let s = orient3d(a, b, c, p);
                assert!(s.signum() == exact || (s == 0.0 && exact == 0.0), "{i} {j}");
                let naive = tetra_signed_volume(p, a, b, c) * -1.0;
                if (naive > 0.0) != (exact > 0.0) || (naive == 0.0) != (exact == 0.0) {
                    naive_wrong += 1;
                }
            }
        }
        assert!(
            naive_wrong > 0,
            "the example must defeat the naive determinant"
        );
    }

    #[test]
    fn near_degenerate_insphere_is_exact() {
        // Points on the sphere of radius 5 with integer coordinates (3-4-5 triples).
        let a = [3.0, 4.0, 0.0];
        let b = [-4.0, 3.0, 0.0];
        let c = [0.0, 3.0, 4.0];
        let d = [0.0, -3.0, -4.0];
        let (a, b) = if orient3d(a, b, c, d) > 0.0 {
            (a, b)
        } else {
            (b, a)
        };
        assert!(orient3d(a, b, c, d) > 0.0);
        let below = f64::from_bits(5.0f64.to_bits() - 1);
        let above = f64::from_bits(5.0f64.to_bits() + 1);
        assert!(insphere(a, b, c, d, [below, 0.0, 0.0]) > 0.0);
        assert!(insphere(a, b, c, d, [above, 0.0, 0.0]) < 0.0);
        assert!(insphere(a, b, c, d, [0.0, 0.0, above]) < 0.0);
        assert_eq!(insphere(a, b, c, d, [0.0, 0.0, 5.0]), 0.0);
        assert_eq!(insphere(a, b, c, d, [5.0, 0.0, 0.0]), 0.0);
    }
}
