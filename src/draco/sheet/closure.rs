//! The closure of a cell sheet by the exterior (reference §4, "2D complex"): the sheet's
//! triangle complex K, thickened in its own surface by ghost vertices around its rim (the
//! exterior beyond the sheet's border, K'), then closed on its two sides by the exterior
//! vertices E_out and E_in: one tetrahedron (t, E_out) and one (t, E_in) per triangle t of
//! K'. Every cell is then interior to a closed pseudo-manifold, so its dual is a closed
//! cell whose outer and inner walls face the exterior, as are its walls along the rim.
//!
//! K' around a cell a: the triangles of K at a form fans (open or one closed cycle); the
//! links (sheet edges in no triangle, attaching cells that are in none) are single
//! neighbours. The pieces are sorted by angle in a's tangent plane and joined by ghosts:
//! one per boundary edge of K (shared by its two cells), two per link (one on each side),
//! and extra ghosts of a alone where the angle between consecutive ghosts exceeds 90°
//! (so that a lone box cell gets 8 dual vertices at its 8 corners). A cell in no triangle
//! and no link gets 4 ghosts around it.

use std::collections::BTreeMap;

use super::SheetComplex;
use crate::draco::closed::ClosedComplex;
use crate::geometry::vec::{Vec3, add, cross, dot, norm, normalize, scale, sub, triangle_cross};
use crate::{Error, ErrorKind, Result};

/// A ghost: the exterior beyond a boundary edge of K, on one side of a link, or in a gap
/// between the pieces around one cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum GhostKey {
    /// Beyond the boundary edge (a, b), a < b.
    Edge(u32, u32),
    /// On side 0 (before b in a's counter-clockwise order) or 1 of the link (a, b), a < b.
    Link(u32, u32, u8),
    /// The k-th extra ghost of cell a in its gap after piece `piece`.
    Gap(u32, u32, u32),
}

/// The closed sheet complex.
#[derive(Debug, Clone)]
pub(crate) struct SheetClosure {
    /// Number of cells (vertices 0..cells); E_out = cells, E_in = cells + 1, then ghosts.
    pub cells: u32,
    /// The triangles of K' (K and the ghost strip), oriented with their normal towards
    /// E_out.
    pub triangles: Vec<[u32; 3]>,
    /// Unit direction of each ghost (index: vertex − cells − 2) away from its cells, in
    /// the sheet's tangent plane.
    pub ghost_directions: Vec<Vec3>,
    /// Unit normal of the sheet at each cell (towards E_out).
    pub normals: Vec<Vec3>,
    /// Tetrahedra (t, E_out) then (t, E_in) of triangle t = i / 2 (even i: E_out).
    pub closed: ClosedComplex,
}

impl SheetClosure {
    /// E_out's vertex.
    pub fn outside(&self) -> u32 {
        self.cells
    }

    /// Whether `v` is a ghost.
    pub fn is_ghost(&self, v: u32) -> bool {
        v >= self.cells + 2
    }

    /// Direction of ghost `v`.
    pub fn ghost_direction(&self, v: u32) -> Vec3 {
        self.ghost_directions[(v - self.cells - 2) as usize]
    }
}

/// An orthonormal basis (u, v) of the plane orthogonal to unit `n`, u × v = n, u from the
/// coordinate axis least aligned with n.
fn tangent_basis(n: Vec3) -> (Vec3, Vec3) {
    let axis = (0..3)
        .min_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
        .unwrap_or(0);
    let mut e = [0.0; 3];
    e[axis] = 1.0;
    let u = normalize(sub(e, scale(n, dot(e, n))));
    (u, cross(n, u))
}

/// Per-cell unit normals: the area-weighted normals of its triangles; cells in no
/// triangle take the mean normal of their link neighbours; the remaining components (no
/// triangle at all) the normal of their best-fit plane (any axis across a line, z for a
/// single cell).
fn cell_normals(sheet: &SheetComplex) -> Vec<Vec3> {
    let n = sheet.labels.len();
    let p = |v: u32| sheet.positions[v as usize];
    let mut sums = vec![[0.0; 3]; n];
    for t in &sheet.triangles {
        let c = triangle_cross(p(t[0]), p(t[1]), p(t[2]));
        for &v in t {
            sums[v as usize] = add(sums[v as usize], c);
        }
    }
    let mut normals: Vec<Option<Vec3>> = sums
        .iter()
        .map(|&s| (norm(s) > 0.0).then(|| normalize(s)))
        .collect();
    let mut neighbours = vec![Vec::new(); n];
    for &[a, b] in &sheet.links {
        neighbours[a as usize].push(b);
        neighbours[b as usize].push(a);
    }
    loop {
        let mut changed = false;
        for v in 0..n {
            if normals[v].is_some() {
                continue;
            }
            let sum = neighbours[v]
                .iter()
                .filter_map(|&w| normals[w as usize])
                .fold([0.0; 3], add);
            if norm(sum) > 0.0 {
                normals[v] = Some(normalize(sum));
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    // Components without a normal yet: best-fit plane of their positions.
    let mut done = vec![false; n];
    for start in 0..n {
        if normals[start].is_some() || done[start] {
            continue;
        }
        let mut component = vec![start];
        done[start] = true;
        let mut k = 0;
        while k < component.len() {
            for &w in &neighbours[component[k]] {
                if !done[w as usize] && normals[w as usize].is_none() {
                    done[w as usize] = true;
                    component.push(w as usize);
                }
            }
            k += 1;
        }
        let normal = plane_normal(component.iter().map(|&v| sheet.positions[v]));
        for v in component {
            normals[v] = Some(normal);
        }
    }
    normals
        .into_iter()
        .map(|x| x.unwrap_or([0.0, 0.0, 1.0]))
        .collect()
}

/// The normal of the best-fit plane of `points`: the smallest principal axis; across a
/// line, the coordinate axis most orthogonal to it; z for a single point.
fn plane_normal(points: impl Iterator<Item = Vec3>) -> Vec3 {
    let points: Vec<Vec3> = points.collect();
    let c = crate::geometry::vec::centroid(points.iter().copied());
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    for p in &points {
        let d = nalgebra::Vector3::from(sub(*p, c));
        m += d * d.transpose();
    }
    let eigen = m.symmetric_eigen();
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]));
    let (small, middle, large) = (
        eigen.eigenvalues[order[0]],
        eigen.eigenvalues[order[1]],
        eigen.eigenvalues[order[2]],
    );
    let axis = |i: usize| -> Vec3 {
        let v = eigen.eigenvectors.column(order[i]);
        [v[0], v[1], v[2]]
    };
    if large <= 0.0 {
        return [0.0, 0.0, 1.0];
    }
    if middle > 1e-6 * large && small < 0.5 * middle {
        return normalize(axis(0));
    }
    // A line (or no preferred plane): the coordinate axis least aligned with the line.
    let line = axis(2);
    let (u, _) = tangent_basis(line);
    let _ = small;
    u
}

/// The angle of direction `d` in the tangent plane (u, v), in [0, 2π).
fn angle(d: Vec3, (u, v): (Vec3, Vec3)) -> f64 {
    let a = dot(d, v).atan2(dot(d, u));
    if a < 0.0 {
        a + std::f64::consts::TAU
    } else {
        a
    }
}

/// The counter-clockwise angle from `from` to `to`, in [0, 2π).
fn ccw(from: f64, to: f64) -> f64 {
    (to - from).rem_euclid(std::f64::consts::TAU)
}

/// One piece of a cell's link: an open fan of K (neighbours in counter-clockwise order)
/// or a link neighbour.
struct Piece {
    /// The neighbours, counter-clockwise.
    neighbours: Vec<u32>,
    /// Whether it is a link (else a fan of K).
    link: bool,
}

/// Closes `sheet` (oriented triangles, links; see the module comment). Fails when the
/// triangles are not consistently oriented or a cell has a closed fan and other pieces
/// (callers clean the sheet first, [`SheetComplex::clean`]).
pub(crate) fn close_sheet(sheet: &SheetComplex) -> Result<SheetClosure> {
    let n = sheet.labels.len() as u32;
    let normals = cell_normals(sheet);
    let p = |v: u32| sheet.positions[v as usize];
    // Counter-clockwise successor maps around each cell.
    let mut successors: Vec<BTreeMap<u32, u32>> = vec![BTreeMap::new(); n as usize];
    for t in &sheet.triangles {
        for k in 0..3 {
            let (a, x, y) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            if successors[a as usize].insert(x, y).is_some() {
                return Err(Error::new(
                    ErrorKind::Algorithm,
                    format!(
                        "sheet triangles around cell {} are not consistently oriented",
                        sheet.labels[a as usize]
                    ),
                ));
            }
        }
    }
    let mut links_of: Vec<Vec<u32>> = vec![Vec::new(); n as usize];
    for &[a, b] in &sheet.links {
        links_of[a as usize].push(b);
        links_of[b as usize].push(a);
    }
    // Boundary edge ghost directions need the triangle on the edge.
    let mut edge_apex: BTreeMap<[u32; 2], u32> = BTreeMap::new();
    for t in &sheet.triangles {
        for k in 0..3 {
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            edge_apex.insert([a.min(b), a.max(b)], c);
        }
    }
    let mut ghosts: BTreeMap<GhostKey, u32> = BTreeMap::new();
    let mut ghost_directions: Vec<Vec3> = Vec::new();
    let mut ghost = |key: GhostKey, direction: Vec3, dirs: &mut Vec<Vec3>| -> u32 {
        *ghosts.entry(key).or_insert_with(|| {
            dirs.push(direction);
            n + 1 + dirs.len() as u32
        })
    };
    let edge_ghost_direction = |a: u32, b: u32| -> Vec3 {
        let c = edge_apex[&[a.min(b), a.max(b)]];
        let w = sub(p(b), p(a));
        let x = sub(p(c), p(a));
        let across = sub(x, scale(w, dot(x, w) / dot(w, w).max(f64::MIN_POSITIVE)));
        let d = normalize(scale(across, -1.0));
        if norm(d) > 0.0 {
            d
        } else {
            normalize(cross(
                normalize(add(normals[a as usize], normals[b as usize])),
                w,
            ))
        }
    };
    let link_ghost_direction = |a: u32, b: u32, side: u8| -> Vec3 {
        // Side 0 precedes b in a's counter-clockwise order: w rotated by −90° about n.
        let w = normalize(sub(p(b), p(a)));
        let nrm = normalize(add(normals[a as usize], normals[b as usize]));
        let nrm = if norm(nrm) > 0.0 {
            nrm
        } else {
            normals[a as usize]
        };
        let d = normalize(cross(w, nrm));
        if side == 0 { d } else { scale(d, -1.0) }
    };
    let mut triangles: Vec<[u32; 3]> = sheet.triangles.clone();
    let mut strip: BTreeMap<[u32; 3], ()> = BTreeMap::new();
    for a in 0..n {
        let basis = tangent_basis(normals[a as usize]);
        let theta = |x: u32| angle(sub(p(x), p(a)), basis);
        let succ = &successors[a as usize];
        let has_pred: Vec<u32> = succ.values().copied().collect();
        let mut pieces: Vec<Piece> = Vec::new();
        let mut seen: Vec<u32> = Vec::new();
        for (&start, _) in succ.iter() {
            if has_pred.contains(&start) {
                continue;
            }
            let mut fan = vec![start];
            let mut x = start;
            while let Some(&y) = succ.get(&x) {
                fan.push(y);
                x = y;
                if fan.len() > succ.len() + 1 {
                    break;
                }
            }
            seen.extend(&fan);
            pieces.push(Piece {
                neighbours: fan,
                link: false,
            });
        }
        let closed_fan = succ.keys().any(|x| !seen.contains(x));
        if closed_fan {
            if !pieces.is_empty() || !links_of[a as usize].is_empty() {
                return Err(Error::new(
                    ErrorKind::Algorithm,
                    format!(
                        "sheet cell {} has a closed fan and other pieces",
                        sheet.labels[a as usize]
                    ),
                ));
            }
            // Interior vertex: K alone closes its link.
            continue;
        }
        for &b in &links_of[a as usize] {
            pieces.push(Piece {
                neighbours: vec![b],
                link: true,
            });
        }
        if pieces.is_empty() {
            // A lone cell: 4 ghosts around it.
            let ids: Vec<u32> = (0..4)
                .map(|k| {
                    let phi = k as f64 * std::f64::consts::FRAC_PI_2;
                    let d = add(scale(basis.0, phi.cos()), scale(basis.1, phi.sin()));
                    ghost(GhostKey::Gap(a, 0, k), d, &mut ghost_directions)
                })
                .collect();
            for k in 0..4 {
                triangles.push([a, ids[k], ids[(k + 1) % 4]]);
            }
            continue;
        }
        pieces.sort_by(|x, y| {
            theta(x.neighbours[0])
                .total_cmp(&theta(y.neighbours[0]))
                .then(x.neighbours[0].cmp(&y.neighbours[0]))
        });
        // The ghosts before and after each piece.
        let ends: Vec<(u32, u32)> = pieces
            .iter()
            .map(|piece| {
                let first = piece.neighbours[0];
                let last = *piece.neighbours.last().expect("non-empty piece");
                if piece.link {
                    let b = first;
                    let (lo, hi) = (a.min(b), a.max(b));
                    // Side 0 precedes hi in lo's order, so it follows lo in hi's order.
                    let (before, after) = if a == lo { (0, 1) } else { (1, 0) };
                    (
                        ghost(
                            GhostKey::Link(lo, hi, before),
                            link_ghost_direction(lo, hi, before),
                            &mut ghost_directions,
                        ),
                        ghost(
                            GhostKey::Link(lo, hi, after),
                            link_ghost_direction(lo, hi, after),
                            &mut ghost_directions,
                        ),
                    )
                } else {
                    (
                        ghost(
                            GhostKey::Edge(a.min(first), a.max(first)),
                            edge_ghost_direction(a, first),
                            &mut ghost_directions,
                        ),
                        ghost(
                            GhostKey::Edge(a.min(last), a.max(last)),
                            edge_ghost_direction(a, last),
                            &mut ghost_directions,
                        ),
                    )
                }
            })
            .collect();
        let mut push = |t: [u32; 3], triangles: &mut Vec<[u32; 3]>| {
            let r = (0..3).min_by_key(|&k| t[k]).expect("3 vertices");
            let canonical = [t[r], t[(r + 1) % 3], t[(r + 2) % 3]];
            if strip.insert(canonical, ()).is_none() {
                triangles.push(t);
            }
        };
        for (i, piece) in pieces.iter().enumerate() {
            let (before, after) = ends[i];
            push([a, before, piece.neighbours[0]], &mut triangles);
            push(
                [a, *piece.neighbours.last().expect("piece"), after],
                &mut triangles,
            );
            // The gap up to the next piece: the angle between this piece's last neighbour
            // and the next one's first (a full turn for a lone piece ending where it
            // starts), less the quarter turn each ghost takes off it.
            let next = &pieces[(i + 1) % pieces.len()];
            let next_before = ends[(i + 1) % pieces.len()].0;
            let last = *piece.neighbours.last().expect("piece");
            let gap = if pieces.len() == 1 && piece.neighbours.len() == 1 {
                std::f64::consts::TAU
            } else {
                ccw(theta(last), theta(next.neighbours[0]))
            };
            let arc = (gap - std::f64::consts::PI).max(0.0);
            let from = angle(ghost_directions[(after - n - 2) as usize], basis);
            let extra =
                ((arc / std::f64::consts::FRAC_PI_2 - 0.01).ceil() as i64 - 1).clamp(0, 3) as u32;
            let mut previous = after;
            for k in 1..=extra {
                let phi = from + arc * k as f64 / (extra + 1) as f64;
                let d = add(scale(basis.0, phi.cos()), scale(basis.1, phi.sin()));
                let g = ghost(GhostKey::Gap(a, i as u32, k), d, &mut ghost_directions);
                push([a, previous, g], &mut triangles);
                previous = g;
            }
            push([a, previous, next_before], &mut triangles);
        }
    }
    let (outside, inside) = (n, n + 1);
    let mut tetrahedra = Vec::with_capacity(2 * triangles.len());
    for t in &triangles {
        tetrahedra.push([t[0], t[1], t[2], outside]);
        tetrahedra.push([t[1], t[0], t[2], inside]);
    }
    Ok(SheetClosure {
        cells: n,
        triangles,
        ghost_directions,
        normals,
        closed: ClosedComplex {
            exterior: n,
            tetrahedra,
            inner_count: 0,
        },
    })
}
