//! Delaunay tetrahedrization of a point file, for cross-checks against CGAL (ctest) and
//! timings.
//!
//! ```text
//! delaunay_xyz tetra  IN.xyz OUT.tets      # "x y z" per line -> sorted tetrahedra
//! delaunay_xyz random N SEED OUT.xyz       # N uniform points in the unit cube
//! delaunay_xyz grid   N SEED JITTER OUT.xyz # N×N×N lattice, each point moved by ±JITTER
//! delaunay_xyz bench  N SEED               # time N random points, print figures
//! ```
//! Output of `tetra`: one finite tetrahedron per line, its four point indices (0-based,
//! input line order, empty lines and `#` comments skipped) sorted ascending, the lines
//! sorted; duplicates of earlier points are left out, as CGAL does. Points are written
//! with 17 significant digits so that they read back bit-exact.

use dracostem::geometry::delaunay::delaunay_3d;
use dracostem::rng::Rng;
use std::io::{BufRead, BufWriter, Write};
use std::process::ExitCode;
use std::time::Instant;

type Res<T> = Result<T, String>;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let run = match args.first().map(String::as_str) {
        Some("tetra") if args.len() == 3 => tetra(&args[1], &args[2]),
        Some("random") if args.len() == 4 => random(&args[1], &args[2], &args[3]),
        Some("grid") if args.len() == 5 => grid(&args[1], &args[2], &args[3], &args[4]),
        Some("bench") if args.len() == 3 => bench(&args[1], &args[2]),
        _ => Err("usage: delaunay_xyz tetra IN OUT | random N SEED OUT | \
                  grid N SEED JITTER OUT | bench N SEED"
            .into()),
    };
    match run {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("delaunay_xyz: {e}");
            ExitCode::FAILURE
        }
    }
}

fn parse<T: std::str::FromStr>(s: &str, what: &str) -> Res<T> {
    s.parse().map_err(|_| format!("bad {what}: {s}"))
}

fn read_xyz(path: &str) -> Res<Vec<[f64; 3]>> {
    let file = std::fs::File::open(path).map_err(|e| format!("{path}: {e}"))?;
    let mut pts = Vec::new();
    for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|e| format!("{path}: {e}"))?;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|s| parse(s, "coordinate"))
            .collect::<Res<_>>()?;
        if v.len() != 3 {
            return Err(format!("{path}:{}: expected 3 coordinates", n + 1));
        }
        pts.push([v[0], v[1], v[2]]);
    }
    Ok(pts)
}

fn write_xyz(path: &str, pts: &[[f64; 3]]) -> Res<()> {
    let file = std::fs::File::create(path).map_err(|e| format!("{path}: {e}"))?;
    let mut w = BufWriter::new(file);
    for p in pts {
        writeln!(w, "{:.17e} {:.17e} {:.17e}", p[0], p[1], p[2]).map_err(|e| e.to_string())?;
    }
    w.flush().map_err(|e| e.to_string())
}

fn tetra(input: &str, output: &str) -> Res<()> {
    let pts = read_xyz(input)?;
    let d = delaunay_3d(&pts).map_err(|e| e.to_string())?;
    let mut tets: Vec<[u32; 4]> = d
        .tetrahedra
        .iter()
        .map(|t| {
            let mut s = *t;
            s.sort_unstable();
            s
        })
        .collect();
    tets.sort_unstable();
    let file = std::fs::File::create(output).map_err(|e| format!("{output}: {e}"))?;
    let mut w = BufWriter::new(file);
    for t in &tets {
        writeln!(w, "{} {} {} {}", t[0], t[1], t[2], t[3]).map_err(|e| e.to_string())?;
    }
    w.flush().map_err(|e| e.to_string())
}

fn random_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Rng::new(seed);
    (0..n)
        .map(|_| [rng.next_f64(), rng.next_f64(), rng.next_f64()])
        .collect()
}

fn random(n: &str, seed: &str, output: &str) -> Res<()> {
    write_xyz(output, &random_points(parse(n, "N")?, parse(seed, "seed")?))
}

fn grid(n: &str, seed: &str, jitter: &str, output: &str) -> Res<()> {
    let (n, jitter): (usize, f64) = (parse(n, "N")?, parse(jitter, "jitter")?);
    let mut rng = Rng::new(parse(seed, "seed")?);
    let mut pts = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let mut p = [i as f64, j as f64, k as f64];
                if jitter > 0.0 {
                    p = p.map(|c| c + rng.uniform(-jitter, jitter));
                }
                pts.push(p);
            }
        }
    }
    write_xyz(output, &pts)
}

fn bench(n: &str, seed: &str) -> Res<()> {
    let pts = random_points(parse(n, "N")?, parse(seed, "seed")?);
    let start = Instant::now();
    let d = delaunay_3d(&pts).map_err(|e| e.to_string())?;
    let secs = start.elapsed().as_secs_f64();
    println!(
        "{} points -> {} tetrahedra in {:.3} s ({:.2} µs/point)",
        pts.len(),
        d.tetrahedra.len(),
        secs,
        secs * 1e6 / pts.len().max(1) as f64
    );
    Ok(())
}
