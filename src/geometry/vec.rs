//! Small helpers on 3-vectors stored as `[f64; 3]` (the library's position type).

/// A 3D point or vector, µm.
pub type Vec3 = [f64; 3];

/// a + b
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a − b
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// s·a
pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// a·b
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// a × b
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// |a|
pub fn norm(a: Vec3) -> f64 {
    dot(a, a).sqrt()
}

/// |a − b|
pub fn distance(a: Vec3, b: Vec3) -> f64 {
    norm(sub(a, b))
}

/// a / |a|, or the zero vector when |a| = 0.
pub fn normalize(a: Vec3) -> Vec3 {
    let n = norm(a);
    if n > 0.0 { scale(a, 1.0 / n) } else { [0.0; 3] }
}

/// Mean of a non-empty set of points (the zero vector for an empty one).
pub fn centroid(points: impl IntoIterator<Item = Vec3>) -> Vec3 {
    let mut sum = [0.0; 3];
    let mut n = 0usize;
    for p in points {
        sum = add(sum, p);
        n += 1;
    }
    if n == 0 {
        sum
    } else {
        scale(sum, 1.0 / n as f64)
    }
}

/// (b − a) × (c − a): normal of triangle abc with length twice its area.
pub fn triangle_cross(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    cross(sub(b, a), sub(c, a))
}

/// Area of triangle abc.
pub fn triangle_area(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    0.5 * norm(triangle_cross(a, b, c))
}

/// Unit normal of triangle abc (right-hand rule), zero when degenerate.
pub fn triangle_normal(a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    normalize(triangle_cross(a, b, c))
}

/// Signed volume of tetrahedron abcd,
/// ((b − a) × (c − a))·(d − a) / 6: positive when d is on the side of abc's normal.
pub fn tetra_signed_volume(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> f64 {
    dot(triangle_cross(a, b, c), sub(d, a)) / 6.0
}

/// Circumcenter of tetrahedron abcd, or `None` when it is (nearly) flat.
pub fn tetra_circumcenter(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> Option<Vec3> {
    let (ba, ca, da) = (sub(b, a), sub(c, a), sub(d, a));
    let det = 2.0 * dot(ba, cross(ca, da));
    let scale_ref = norm(ba) * norm(ca) * norm(da);
    if det.abs() <= 1e-12 * scale_ref || det == 0.0 {
        return None;
    }
    let t = add(
        add(
            scale(cross(ca, da), dot(ba, ba)),
            scale(cross(da, ba), dot(ca, ca)),
        ),
        scale(cross(ba, ca), dot(da, da)),
    );
    Some(add(a, scale(t, 1.0 / det)))
}

/// Circumcenter of triangle abc (in its plane), or `None` when it is degenerate.
pub fn triangle_circumcenter(a: Vec3, b: Vec3, c: Vec3) -> Option<Vec3> {
    let (ba, ca) = (sub(b, a), sub(c, a));
    let n = cross(ba, ca);
    let nn = dot(n, n);
    if nn <= 1e-24 * dot(ba, ba) * dot(ca, ca) || nn == 0.0 {
        return None;
    }
    let t = add(
        scale(cross(n, ba), dot(ca, ca)),
        scale(cross(ca, n), dot(ba, ba)),
    );
    Some(add(a, scale(t, 1.0 / (2.0 * nn))))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circumcenters_are_equidistant() {
        let (a, b, c, d) = (
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 3.0, 0.0],
            [0.0, 0.0, 4.0],
        );
        let o = tetra_circumcenter(a, b, c, d).unwrap();
        assert!(
            (o[0] - 1.0).abs() < 1e-12 && (o[1] - 1.5).abs() < 1e-12 && (o[2] - 2.0).abs() < 1e-12
        );
        let t = triangle_circumcenter(a, b, c).unwrap();
        assert!((distance(t, a) - distance(t, b)).abs() < 1e-12);
        assert!((distance(t, a) - distance(t, c)).abs() < 1e-12);
        assert!(tetra_circumcenter(a, b, c, [1.0, 1.0, 0.0]).is_none());
        assert!((tetra_signed_volume(a, b, c, d) - 4.0).abs() < 1e-12);
        assert!((triangle_area(a, b, c) - 3.0).abs() < 1e-12);
    }
}
