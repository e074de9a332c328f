//! Describes the intersecting triangle pairs of a mesh file, to see what kind of tangle is
//! left: `crossing_report MESH.ply`. Prints, per pair, how many cell labels and vertices the
//! two triangles share, and groups the pairs into tangles (pairs whose triangles share a
//! vertex belong to one tangle) with the cells each tangle involves.
use dracostem::mesh::TissueMesh;
use dracostem::mesh::intersections::crossing_triangle_pairs;
use std::collections::{BTreeMap, BTreeSet};

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

fn shared<T: PartialEq>(a: &[T], b: &[T]) -> usize {
    a.iter().filter(|x| b.contains(x)).count()
}

fn centroid(mesh: &TissueMesh, t: usize) -> [f64; 3] {
    let [a, b, c] = mesh.triangles[t].map(|v| mesh.vertices[v as usize]);
    std::array::from_fn(|k| (a[k] + b[k] + c[k]) / 3.0)
}

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: crossing_report MESH.ply");
    let mesh = dracostem::io::read(std::path::Path::new(&path)).unwrap();
    let pairs = crossing_triangle_pairs(&mesh);
    println!(
        "{} triangles, {} intersecting pairs",
        mesh.triangles.len(),
        pairs.len()
    );
    let mut kinds: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    for &[t, u] in &pairs {
        let (t, u) = (t as usize, u as usize);
        let key = (
            shared(&mesh.triangle_cells[t], &mesh.triangle_cells[u]),
            shared(&mesh.triangles[t], &mesh.triangles[u]),
        );
        *kinds.entry(key).or_default() += 1;
    }
    for ((l, v), n) in &kinds {
        println!("  {n:5} pairs sharing {l} cell labels and {v} vertices");
    }
    // Tangles: union of pair triangles, joined by pairs and by shared vertices.
    let mut tris: Vec<usize> = pairs.iter().flatten().map(|&t| t as usize).collect();
    tris.sort_unstable();
    tris.dedup();
    let index = |t: usize| tris.binary_search(&t).unwrap();
    let mut parent: Vec<usize> = (0..tris.len()).collect();
    let union = |a: usize, b: usize, parent: &mut Vec<usize>| {
        let (ra, rb) = (find(parent, a), find(parent, b));
        parent[ra] = rb;
    };
    for &[t, u] in &pairs {
        union(index(t as usize), index(u as usize), &mut parent);
    }
    let mut by_vertex: BTreeMap<u32, usize> = BTreeMap::new();
    for (i, &t) in tris.iter().enumerate() {
        for &v in &mesh.triangles[t] {
            if let Some(&j) = by_vertex.get(&v) {
                union(i, j, &mut parent);
            } else {
                by_vertex.insert(v, i);
            }
        }
    }
    let mut tangles: BTreeMap<usize, (usize, BTreeSet<u32>, [f64; 3])> = BTreeMap::new();
    for (i, &t) in tris.iter().enumerate() {
        let r = find(&mut parent, i);
        let e = tangles
            .entry(r)
            .or_insert((0, BTreeSet::new(), centroid(&mesh, t)));
        e.0 += 1;
        e.1.extend(mesh.triangle_cells[t]);
    }
    if let Some(image) = std::env::args().nth(2) {
        describe_against_image(&mesh, &pairs, &image);
    }
    println!("{} tangles", tangles.len());
    let mut list: Vec<_> = tangles.values().collect();
    list.sort_by_key(|t| std::cmp::Reverse(t.0));
    for (n, cells, c) in list.iter().take(40) {
        println!(
            "  {n:4} triangles at ({:.1}, {:.1}, {:.1}) µm, cells {:?}",
            c[0], c[1], c[2], cells
        );
    }
}

/// Per pair: each triangle's cells, whether the image has that wall, and how far its
/// vertices are from the image boundary of its two cells.
fn describe_against_image(mesh: &TissueMesh, pairs: &[[u32; 2]], image: &str) {
    use dracostem::stem::image_target::{BoundaryOptions, ImageBoundary};
    let volume = dracostem::image::load(image, &Default::default()).unwrap();
    let boundary = ImageBoundary::build(&volume, &BoundaryOptions::default());
    let describe = |t: usize| {
        let pair = mesh.triangle_cells[t];
        let key = if pair[0] < pair[1] {
            pair
        } else {
            [pair[1], pair[0]]
        };
        let d: Vec<String> = mesh.triangles[t]
            .iter()
            .map(|&v| {
                let x = mesh.vertices[v as usize];
                match boundary.wall_target(key, x, 50.0) {
                    Some(p) => format!("{:.2}", dist(p, x)),
                    None => "-".into(),
                }
            })
            .collect();
        format!(
            "{:?} wall {} d [{}]",
            pair,
            boundary.has_wall(key),
            d.join(" ")
        )
    };
    for &[t, u] in pairs {
        println!("  {} x {}", describe(t as usize), describe(u as usize));
    }
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}
