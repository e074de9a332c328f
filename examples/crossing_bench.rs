//! Times the exact intersection check of a mesh file: `crossing_bench MESH.ply [runs]`.
use dracostem::mesh::intersections::crossing_triangle_pairs;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mesh = dracostem::io::read(std::path::Path::new(&args[0])).unwrap();
    let runs: usize = args.get(1).map_or(5, |r| r.parse().unwrap());
    for _ in 0..runs {
        let t = Instant::now();
        let n = crossing_triangle_pairs(&mesh).len();
        println!(
            "{} triangles: {n} intersecting pairs in {:.4} s",
            mesh.triangles.len(),
            t.elapsed().as_secs_f64()
        );
        let t = Instant::now();
        let n = local_all(&mesh);
        println!(
            "  local check of all: {n} pairs in {:.4} s",
            t.elapsed().as_secs_f64()
        );
    }
}

/// The local check of every triangle, for comparison with the whole-mesh check.
#[allow(dead_code)]
fn local_all(mesh: &dracostem::mesh::TissueMesh) -> usize {
    let all: Vec<u32> = (0..mesh.triangles.len() as u32).collect();
    dracostem::mesh::intersections::crossings_involving(mesh, &all).len()
}
