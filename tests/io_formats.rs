//! Every writer's output read back by an independent minimal reader written here (not the
//! library's own code): VTU and MSH parsed and checked for counts, labels and physical
//! groups; PLY through the library reader plus an independent header / size check; OBJ
//! groups, counts and orientation.

mod common_voxel_mesh;

use common_voxel_mesh::{EXTERIOR, four_cubes, signed_volume, six_cells, two_cubes};
use dracostem::io::{self, Format, WriteOptions};
use dracostem::mesh::{CellProperties, TissueMesh, invariants};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::PathBuf;

fn temp_path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dracostem_io_tests_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn meshes() -> Vec<(&'static str, TissueMesh)> {
    vec![
        ("two_cubes", two_cubes()),
        ("four_cubes", four_cubes()),
        ("six_cells", six_cells()),
    ]
}

fn cell_labels(mesh: &TissueMesh) -> BTreeSet<u32> {
    mesh.triangle_cells
        .iter()
        .flatten()
        .copied()
        .filter(|&l| l != mesh.exterior)
        .collect()
}

fn sorted(t: [u32; 3]) -> [u32; 3] {
    let mut s = t;
    s.sort_unstable();
    s
}

/// Unique undirected edges, computed independently.
fn unique_edges(mesh: &TissueMesh) -> BTreeSet<(u32, u32)> {
    mesh.triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect()
}

/// Junction edges computed independently: edges whose triangles carry ≥ 3 labels.
fn junction_edges(mesh: &TissueMesh) -> BTreeMap<(u32, u32), BTreeSet<u32>> {
    let mut labels: BTreeMap<(u32, u32), BTreeSet<u32>> = BTreeMap::new();
    for (t, pair) in mesh.triangles.iter().zip(&mesh.triangle_cells) {
        for k in 0..3 {
            let e = (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]));
            labels.entry(e).or_default().extend(pair);
        }
    }
    labels.retain(|_, l| l.len() >= 3);
    labels
}

#[test]
fn test_meshes_are_valid() {
    for (name, mesh) in meshes() {
        invariants::check(&mesh).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

// ------------------------------------------------------------------------------- PLY

/// Independent PLY header parse: (format, [(element, count, [property lines])]).
/// An element of a PLY header: name, count, property declarations.
type PlyElement = (String, usize, Vec<String>);

fn ply_header(bytes: &[u8]) -> (String, Vec<PlyElement>, usize) {
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .expect("end_header");
    let text = std::str::from_utf8(&bytes[..end]).unwrap();
    let mut format = String::new();
    let mut elements: Vec<PlyElement> = Vec::new();
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first() {
            Some(&"format") => format = w[1].to_string(),
            Some(&"element") => elements.push((w[1].to_string(), w[2].parse().unwrap(), vec![])),
            Some(&"property") => elements.last_mut().unwrap().2.push(w[1..].join(" ")),
            _ => {}
        }
    }
    (format, elements, end + 11)
}

#[test]
fn ply_roundtrip_and_independent_header_check() {
    for (name, mesh) in meshes() {
        let mut props = CellProperties::new();
        for l in cell_labels(&mesh) {
            props.set("area_target", l, f64::from(l) * 0.5).unwrap();
        }
        for ascii in [false, true] {
            let path = temp_path(&format!("{name}_{ascii}.ply"));
            let options = WriteOptions {
                cell_properties: Some(&props),
                ascii,
            };
            io::write_with(&mesh, &path, Format::Ply, &options).unwrap();
            let (read, read_props) = io::ply::read_ply_with_properties(&path).unwrap();
            assert_eq!(read, mesh, "{name} ascii={ascii}");
            assert_eq!(read_props, props);

            let bytes = std::fs::read(&path).unwrap();
            let (format, elements, body) = ply_header(&bytes);
            let expected_format = if ascii {
                "ascii"
            } else {
                "binary_little_endian"
            };
            assert_eq!(format, expected_format);
            let counts: Vec<(&str, usize)> =
                elements.iter().map(|(n, c, _)| (n.as_str(), *c)).collect();
            let cells = cell_labels(&mesh).len();
            assert_eq!(
                counts,
                [
                    ("vertex", mesh.vertices.len()),
                    ("face", mesh.triangles.len()),
                    ("edge", unique_edges(&mesh).len()),
                    ("volume", cells),
                ]
            );
            assert_eq!(
                elements[1].2,
                ["list int int vertex_index", "int label_a", "int label_b"]
            );
            assert_eq!(elements[3].2[..2], ["list int int face_index", "int label"]);
            assert_eq!(elements[3].2[2], "double area_target");
            if !ascii {
                // Body size from the header: vertices 3 doubles; faces 1 + 3 + 2 ints;
                // edges 2 ints; volumes: 1 + faces + 1 ints + 1 double. Every triangle is in
                // one volume per cell side.
                let sides: usize = mesh
                    .triangle_cells
                    .iter()
                    .map(|p| 1 + usize::from(p[1] != EXTERIOR))
                    .sum();
                let expected = 24 * mesh.vertices.len()
                    + 24 * mesh.triangles.len()
                    + 8 * unique_edges(&mesh).len()
                    + (8 + 8) * cells
                    + 4 * sides;
                assert_eq!(bytes.len() - body, expected, "{name}");
            } else {
                let body_text = std::str::from_utf8(&bytes[body..]).unwrap();
                let rows = body_text.lines().count();
                assert_eq!(
                    rows,
                    mesh.vertices.len() + mesh.triangles.len() + unique_edges(&mesh).len() + cells
                );
            }
        }
    }
}

// ------------------------------------------------------------------------------- VTU

/// The text content of the `<DataArray>` named `name`, and its opening tag.
fn vtu_array<'a>(xml: &'a str, name: &str) -> (&'a str, Vec<String>) {
    let key = format!("Name=\"{name}\"");
    let at = xml.find(&key).unwrap_or_else(|| panic!("no array {name}"));
    let open_start = xml[..at].rfind("<DataArray").unwrap();
    let open_end = at + xml[at..].find('>').unwrap();
    let close = open_end + xml[open_end..].find("</DataArray>").unwrap();
    (
        &xml[open_start..=open_end],
        xml[open_end + 1..close]
            .split_whitespace()
            .map(str::to_string)
            .collect(),
    )
}

fn attribute(tag: &str, name: &str) -> String {
    let key = format!("{name}=\"");
    let at = tag
        .find(&key)
        .unwrap_or_else(|| panic!("no {name} in {tag}"))
        + key.len();
    tag[at..at + tag[at..].find('"').unwrap()].to_string()
}

#[test]
fn vtu_read_back_independently() {
    for (name, mesh) in meshes() {
        let mut props = CellProperties::new();
        let labels = cell_labels(&mesh);
        let first = *labels.iter().next().unwrap();
        props.set("pressure", first, 2.5).unwrap();
        let path = temp_path(&format!("{name}.vtu"));
        let options = WriteOptions {
            cell_properties: Some(&props),
            ascii: false,
        };
        io::write_with(&mesh, &path, Format::Vtu, &options).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        assert!(xml.starts_with("<?xml") && xml.contains("type=\"UnstructuredGrid\""));
        let piece = &xml[xml.find("<Piece").unwrap()..];
        let piece = &piece[..piece.find('>').unwrap()];
        assert_eq!(
            attribute(piece, "NumberOfPoints"),
            mesh.vertices.len().to_string()
        );
        assert_eq!(
            attribute(piece, "NumberOfCells"),
            mesh.triangles.len().to_string()
        );

        let (tag, points) = vtu_array(&xml, "Points");
        assert_eq!(attribute(tag, "NumberOfComponents"), "3");
        let coords: Vec<f64> = points.iter().map(|p| p.parse().unwrap()).collect();
        let expected: Vec<f64> = mesh.vertices.iter().flatten().copied().collect();
        assert_eq!(coords, expected);

        let ints = |n: &str| -> Vec<u32> {
            vtu_array(&xml, n)
                .1
                .iter()
                .map(|v| v.parse().unwrap())
                .collect()
        };
        let conn = ints("connectivity");
        assert_eq!(
            conn,
            mesh.triangles.iter().flatten().copied().collect::<Vec<_>>()
        );
        let offsets = ints("offsets");
        assert_eq!(offsets.len(), mesh.triangles.len());
        assert_eq!(*offsets.last().unwrap() as usize, conn.len());
        assert!(ints("types").iter().all(|&t| t == 5));
        let (tag, _) = vtu_array(&xml, "BoundaryLabels");
        assert_eq!(attribute(tag, "NumberOfComponents"), "2");
        assert_eq!(
            ints("BoundaryLabels"),
            mesh.triangle_cells
                .iter()
                .flatten()
                .copied()
                .collect::<Vec<_>>()
        );
        assert_eq!(
            ints("CellLabels"),
            labels.iter().copied().collect::<Vec<_>>()
        );
        assert_eq!(ints("ExteriorLabel"), vec![EXTERIOR]);
        let epidermis = ints("epidermis");
        for (e, p) in epidermis.iter().zip(&mesh.triangle_cells) {
            assert_eq!(*e == 1, p[1] == EXTERIOR);
        }
        // User values: per cell in field data, per triangle side in cell data.
        let field = vtu_array(&xml, "cell_pressure").1;
        assert_eq!(field.len(), labels.len());
        assert_eq!(field[0], "2.5");
        assert!(field[1..].iter().all(|v| v == "nan"));
        let sides = vtu_array(&xml, "pressure").1;
        assert_eq!(sides.len(), 2 * mesh.triangles.len());
        for (k, v) in sides.iter().enumerate() {
            let label = mesh.triangle_cells[k / 2][k % 2];
            assert_eq!(v == "2.5", label == first, "{name} side {k}");
        }
    }
}

// ------------------------------------------------------------------------------- MSH

/// A minimal independent MSH 4.1 ASCII reader.
#[derive(Default)]
struct Msh {
    names: HashMap<(u32, u32), String>,
    /// (dim, entity tag) → physical tags.
    entity_physicals: HashMap<(u32, u32), Vec<u32>>,
    /// volume tag → bounding surfaces (signed).
    volume_bounds: HashMap<u32, Vec<i64>>,
    nodes: HashMap<u32, [f64; 3]>,
    /// (dim, entity tag, element type) blocks of node-tag lists.
    elements: Vec<(u32, u32, u32, Vec<Vec<u32>>)>,
    element_count: usize,
}

fn read_msh(text: &str) -> Msh {
    let mut msh = Msh::default();
    let all: Vec<&str> = text.lines().collect();
    let mut at = 0usize;
    let mut next = || {
        at += 1;
        *all.get(at - 1).expect("unexpected end of file")
    };
    let nums = |l: &str| -> Vec<f64> { l.split_whitespace().map(|w| w.parse().unwrap()).collect() };
    assert_eq!(next(), "$MeshFormat");
    assert_eq!(next(), "4.1 0 8");
    assert_eq!(next(), "$EndMeshFormat");
    for _ in 0..4 {
        let section = next();
        match section {
            "$PhysicalNames" => {
                let n: usize = next().parse().unwrap();
                for _ in 0..n {
                    let l = next();
                    let mut w = l.splitn(3, ' ');
                    let dim: u32 = w.next().unwrap().parse().unwrap();
                    let tag: u32 = w.next().unwrap().parse().unwrap();
                    let name = w.next().unwrap().trim_matches('"').to_string();
                    msh.names.insert((dim, tag), name);
                }
                assert_eq!(next(), "$EndPhysicalNames");
            }
            "$Entities" => {
                let c = nums(next());
                assert_eq!(c[0], 0.0);
                for (dim, count) in [(1u32, c[1]), (2, c[2]), (3, c[3])] {
                    for _ in 0..count as usize {
                        let v = nums(next());
                        let tag = v[0] as u32;
                        let np = v[7] as usize;
                        let phys: Vec<u32> = v[8..8 + np].iter().map(|&x| x as u32).collect();
                        let nb = v[8 + np] as usize;
                        let bounds: Vec<i64> =
                            v[9 + np..9 + np + nb].iter().map(|&x| x as i64).collect();
                        assert_eq!(v.len(), 9 + np + nb);
                        msh.entity_physicals.insert((dim, tag), phys);
                        if dim == 3 {
                            msh.volume_bounds.insert(tag, bounds);
                        }
                    }
                }
                assert_eq!(next(), "$EndEntities");
            }
            "$Nodes" => {
                let h = nums(next());
                for _ in 0..h[0] as usize {
                    let b = nums(next());
                    let n = b[3] as usize;
                    let tags: Vec<u32> = (0..n).map(|_| next().parse().unwrap()).collect();
                    for t in tags {
                        let p = nums(next());
                        assert!(
                            msh.nodes.insert(t, [p[0], p[1], p[2]]).is_none(),
                            "node {t} twice"
                        );
                    }
                }
                assert_eq!(msh.nodes.len(), h[1] as usize);
                assert_eq!(next(), "$EndNodes");
            }
            "$Elements" => {
                let h = nums(next());
                msh.element_count = h[1] as usize;
                let mut seen = BTreeSet::new();
                for _ in 0..h[0] as usize {
                    let b = nums(next());
                    let mut block = Vec::new();
                    for _ in 0..b[3] as usize {
                        let e: Vec<u32> = nums(next()).iter().map(|&x| x as u32).collect();
                        assert!(seen.insert(e[0]), "element tag {} twice", e[0]);
                        block.push(e[1..].to_vec());
                    }
                    msh.elements
                        .push((b[0] as u32, b[1] as u32, b[2] as u32, block));
                }
                assert_eq!(seen.len(), msh.element_count);
                assert_eq!(next(), "$EndElements");
            }
            other => panic!("unexpected section {other}"),
        }
    }
    msh
}

#[test]
fn msh_read_back_independently() {
    for (name, mesh) in meshes() {
        let path = temp_path(&format!("{name}.msh"));
        io::write(&mesh, &path, Format::Msh).unwrap();
        let msh = read_msh(&std::fs::read_to_string(&path).unwrap());
        // Every used vertex once, at its position.
        let used: BTreeSet<u32> = mesh.triangles.iter().flatten().copied().collect();
        assert_eq!(msh.nodes.len(), used.len());
        for v in &used {
            assert_eq!(msh.nodes[&(v + 1)], mesh.vertices[*v as usize]);
        }
        // Walls: expected physical surface names from the labels, independently.
        let mut expected_walls: BTreeMap<String, Vec<[u32; 3]>> = BTreeMap::new();
        for (t, &[a, b]) in mesh.triangles.iter().zip(&mesh.triangle_cells) {
            let (key, tri) = if b == EXTERIOR {
                (format!("outer_{a}"), *t)
            } else if a < b {
                (format!("wall_{a}_{b}"), *t)
            } else {
                (format!("wall_{b}_{a}"), [t[0], t[2], t[1]])
            };
            expected_walls.entry(key).or_default().push(tri);
        }
        let mut got_walls: BTreeMap<String, Vec<[u32; 3]>> = BTreeMap::new();
        let mut got_junctions: BTreeMap<(u32, u32), String> = BTreeMap::new();
        for (dim, tag, ty, block) in &msh.elements {
            let phys = &msh.entity_physicals[&(*dim, *tag)];
            assert_eq!(phys.len(), 1);
            let pname = msh.names[&(*dim, phys[0])].clone();
            match (dim, ty) {
                (2, 2) => {
                    let list = got_walls.entry(pname).or_default();
                    list.extend(block.iter().map(|e| [e[0] - 1, e[1] - 1, e[2] - 1]));
                }
                (1, 1) => {
                    for e in block {
                        let (a, b) = (e[0] - 1, e[1] - 1);
                        let old = got_junctions.insert((a.min(b), a.max(b)), pname.clone());
                        assert!(old.is_none(), "junction edge twice");
                    }
                }
                _ => panic!("unexpected block dim {dim} type {ty}"),
            }
        }
        for list in expected_walls.values_mut().chain(got_walls.values_mut()) {
            // Compare triangles up to rotation, keeping orientation.
            for t in list.iter_mut() {
                let m = (0..3).min_by_key(|&k| t[k]).unwrap();
                *t = [t[m], t[(m + 1) % 3], t[(m + 2) % 3]];
            }
            list.sort_unstable();
        }
        assert_eq!(got_walls, expected_walls, "{name}");
        // Junctions: exactly the edges with ≥ 3 labels, names from their label sets.
        let expected = junction_edges(&mesh);
        assert_eq!(got_junctions.len(), expected.len(), "{name}");
        for (edge, labels) in &expected {
            let mut want = String::from("junction");
            for l in labels.iter().filter(|&&l| l != EXTERIOR) {
                want.push_str(&format!("_{l}"));
            }
            if labels.contains(&EXTERIOR) {
                want.push_str("_ext");
            }
            let got = &got_junctions[edge];
            assert!(
                got == &want || got.starts_with(&format!("{want}_")),
                "{got} vs {want}"
            );
        }
        // Volumes: bounded by exactly the walls of their cell, signed by orientation.
        let cells = cell_labels(&mesh);
        assert_eq!(msh.volume_bounds.len(), cells.len());
        let surface_name = |s: i64| {
            msh.names[&(2, msh.entity_physicals[&(2, s.unsigned_abs() as u32)][0])].clone()
        };
        for (i, label) in cells.iter().enumerate() {
            let bounds = &msh.volume_bounds[&(i as u32 + 1)];
            let mut names: Vec<(String, bool)> =
                bounds.iter().map(|&s| (surface_name(s), s > 0)).collect();
            names.sort();
            let mut want: Vec<(String, bool)> = expected_walls
                .keys()
                .filter_map(|k| {
                    let parts: Vec<u32> =
                        k.split('_').skip(1).map(|p| p.parse().unwrap()).collect();
                    parts
                        .iter()
                        .position(|p| p == label)
                        .map(|pos| (k.clone(), pos == 0))
                })
                .collect();
            want.sort();
            assert_eq!(names, want, "{name} cell {label}");
        }
        assert_eq!(msh.element_count, mesh.triangles.len() + expected.len());
    }
}

#[test]
fn msh_junction_lines_of_four_cubes() {
    let mesh = four_cubes();
    let path = temp_path("four_cubes_lines.msh");
    io::write(&mesh, &path, Format::Msh).unwrap();
    let msh = read_msh(&std::fs::read_to_string(&path).unwrap());
    let curves: BTreeSet<String> = msh
        .names
        .iter()
        .filter(|((dim, _), _)| *dim == 1)
        .map(|(_, n)| n.clone())
        .collect();
    // The central vertical edge (4 cells), then per cell pair meeting the exterior: the
    // top and bottom segments and the vertical side edge form one chain per pair.
    assert!(curves.contains("junction_2_3_4_5"));
    for pair in ["2_3", "2_4", "3_5", "4_5"] {
        assert!(
            curves.contains(&format!("junction_{pair}_ext")),
            "{pair}: {curves:?}"
        );
    }
    // Top and bottom corners of each cube's outer vertical edge: cells alone meet the
    // exterior there, no junction; so 1 + 4 (+ possible splits at the central edge ends).
    assert!(curves.len() >= 5);
}

// ------------------------------------------------------------------------------- OBJ

#[test]
fn obj_groups_counts_and_orientation() {
    for (name, mesh) in meshes() {
        let path = temp_path(&format!("{name}.obj"));
        io::write(&mesh, &path, Format::Obj).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut points = Vec::new();
        let mut groups: BTreeMap<String, Vec<[u32; 3]>> = BTreeMap::new();
        let mut current = None;
        for line in text.lines() {
            let w: Vec<&str> = line.split_whitespace().collect();
            match w.first() {
                Some(&"v") => points.push([1, 2, 3].map(|k| w[k].parse::<f64>().unwrap())),
                Some(&"g") => current = Some(w[1].to_string()),
                Some(&"f") => groups
                    .entry(current.clone().expect("face before group"))
                    .or_default()
                    .push([1, 2, 3].map(|k| w[k].parse::<u32>().unwrap() - 1)),
                _ => {}
            }
        }
        assert_eq!(points, mesh.vertices);
        let cells = cell_labels(&mesh);
        assert_eq!(groups.len(), cells.len());
        for label in &cells {
            let faces = &groups[&format!("cell_{label}")];
            let expected = mesh
                .triangle_cells
                .iter()
                .filter(|p| p.contains(label))
                .count();
            assert_eq!(faces.len(), expected);
            assert!(
                signed_volume(&points, faces) > 0.0,
                "{name} cell {label} outward"
            );
            let set: BTreeSet<[u32; 3]> = faces.iter().map(|&t| sorted(t)).collect();
            assert_eq!(set.len(), faces.len());
        }
        let total: usize = groups.values().map(Vec::len).sum();
        let interior = mesh
            .triangle_cells
            .iter()
            .filter(|p| p[1] != EXTERIOR)
            .count();
        assert_eq!(total, mesh.triangles.len() + interior);
    }
}

#[test]
fn unknown_extension_is_invalid_argument() {
    let e = Format::from_path(&temp_path("mesh.stl")).unwrap_err();
    assert_eq!(e.kind, dracostem::ErrorKind::InvalidArgument);
}
