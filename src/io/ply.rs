//! PLY in the cell-complex convention of the openalea `cellcomplex` library (reference §7):
//!
//! ```text
//! element vertex N   double x, y, z (µm)
//! element face F     list int int vertex_index, int label_a, int label_b
//! element edge E     int source, int target
//! element volume C   list int int face_index, int label, double <user property>...
//! ```
//!
//! Decisions:
//! - Faces are the mesh triangles, oriented by the [`TissueMesh`] convention: the normal
//!   points from `label_a` into `label_b` (`label_b` may be the exterior, given by the
//!   header comment `exterior_label`). A volume's `face_index` list is unsigned: face `f`
//!   is outward for volume `v` exactly when `label_a[f]` is `v`'s label. The lists are
//!   0-based and unsigned, as `cellcomplex`'s `read_ply_property_topomesh` expects them (the
//!   "oriented" Sainsbury variant uses signed 1-based indices instead; the labels already
//!   carry the orientation, so we keep the reader-compatible form).
//! - Coordinates and user values are `double` for exact round trips (note: the Python
//!   `cellcomplex` reader knows `float` but not `double`, and ASCII only).
//! - Edges are the unique mesh edges (sorted vertex pairs), as `cellcomplex` lists them.
//! - Binary little-endian by default, ASCII on request; labels are written as `int` when
//!   they all fit, `uint` otherwise.
//!
//! The reader takes ASCII, binary little- and big-endian, any scalar type, faces named
//! `vertex_index` or `vertex_indices`, and the original `cellcomplex` files (edges with
//! `face_index` and `length`, unoriented faces without labels, 0-based volume face lists as
//! `save_ply_property_topomesh` writes them or signed 1-based ones as the "oriented"
//! `save_ply_cellcomplex_topomesh` writes them): there the face labels come
//! from the volumes (a face in one volume is an outer wall), the exterior is 1 unless a
//! volume uses it (then 0, then the largest label + 1), polygons are split into fans, and
//! the orientation is repaired with [`TissueMesh::orient_cells`].

use crate::io::{io_error, write_error};
use crate::mesh::user_properties::validate_name;
use crate::mesh::{CellProperties, TissueMesh, Topology};
use crate::{Error, ErrorKind, Result};
use std::io::Write;
use std::path::Path;

/// How the PLY body is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// Human-readable text.
    Ascii,
    /// Binary little-endian (the default).
    BinaryLittleEndian,
}

/// Header comment giving the exterior label.
const EXTERIOR_COMMENT: &str = "exterior_label";

/// Writes `mesh` (and the user per-cell `properties`, as volume properties) as PLY.
pub fn write_ply(
    mesh: &TissueMesh,
    properties: Option<&CellProperties>,
    encoding: Encoding,
    out: &mut dyn Write,
) -> Result<()> {
    let topo = Topology::new(mesh);
    let wide = mesh
        .triangle_cells
        .iter()
        .flatten()
        .any(|&l| l > i32::MAX as u32);
    let label_type = if wide { "uint" } else { "int" };
    let mut header = String::new();
    header.push_str("ply\n");
    header.push_str(match encoding {
        Encoding::Ascii => "format ascii 1.0\n",
        Encoding::BinaryLittleEndian => "format binary_little_endian 1.0\n",
    });
    header
        .push_str("comment dracostem cell complex: face normals point from label_a into label_b\n");
    header.push_str(&format!("comment {EXTERIOR_COMMENT} {}\n", mesh.exterior));
    header.push_str(&format!("element vertex {}\n", mesh.vertices.len()));
    header.push_str("property double x\nproperty double y\nproperty double z\n");
    header.push_str(&format!("element face {}\n", mesh.triangles.len()));
    header.push_str("property list int int vertex_index\n");
    header.push_str(&format!(
        "property {label_type} label_a\nproperty {label_type} label_b\n"
    ));
    header.push_str(&format!("element edge {}\n", topo.edges.len()));
    header.push_str("property int source\nproperty int target\n");
    header.push_str(&format!("element volume {}\n", topo.cell_labels.len()));
    header.push_str(&format!(
        "property list int int face_index\nproperty {label_type} label\n"
    ));
    let user: Vec<_> = properties.map(|p| p.iter().collect()).unwrap_or_default();
    for p in &user {
        header.push_str(&format!("property double {}\n", p.name));
    }
    header.push_str("end_header\n");
    out.write_all(header.as_bytes()).map_err(write_error)?;

    let mut body = Body::new(encoding);
    for p in &mesh.vertices {
        body.f64s(p);
        body.end_row();
    }
    for (tri, pair) in mesh.triangles.iter().zip(&mesh.triangle_cells) {
        body.u32(3);
        body.u32s(tri);
        body.u32s(pair);
        body.end_row();
    }
    for edge in &topo.edges {
        body.u32s(edge);
        body.end_row();
    }
    for (i, faces) in topo.cell_triangles.rows().enumerate() {
        let label = topo.cell_labels[i];
        body.u32(faces.len() as u32);
        body.u32s(faces);
        body.u32(label);
        for p in &user {
            body.f64s(&[p.value_or_nan(label)]);
        }
        body.end_row();
        if body.buf.len() > 1 << 20 {
            body.flush(out)?;
        }
    }
    body.flush(out)
}

/// The body being encoded, flushed by chunks.
struct Body {
    encoding: Encoding,
    buf: Vec<u8>,
    row_start: bool,
}

impl Body {
    fn new(encoding: Encoding) -> Self {
        Body {
            encoding,
            buf: Vec::with_capacity(1 << 16),
            row_start: true,
        }
    }

    fn separator(&mut self) {
        if self.encoding == Encoding::Ascii && !self.row_start {
            self.buf.push(b' ');
        }
        self.row_start = false;
    }

    fn u32(&mut self, v: u32) {
        self.separator();
        match self.encoding {
            Encoding::Ascii => self.buf.extend_from_slice(v.to_string().as_bytes()),
            Encoding::BinaryLittleEndian => self.buf.extend_from_slice(&v.to_le_bytes()),
        }
    }

    fn u32s(&mut self, vs: &[u32]) {
        for &v in vs {
            self.u32(v);
        }
    }

    fn f64s(&mut self, vs: &[f64]) {
        for &v in vs {
            self.separator();
            match self.encoding {
                Encoding::Ascii => self.buf.extend_from_slice(format_f64(v).as_bytes()),
                Encoding::BinaryLittleEndian => self.buf.extend_from_slice(&v.to_le_bytes()),
            }
        }
    }

    fn end_row(&mut self) {
        if self.encoding == Encoding::Ascii {
            self.buf.push(b'\n');
        }
        self.row_start = true;
    }

    fn flush(&mut self, out: &mut dyn Write) -> Result<()> {
        out.write_all(&self.buf).map_err(write_error)?;
        self.buf.clear();
        Ok(())
    }
}

/// Shortest round-trip decimal form; `nan`, `inf`, `-inf` for the non-finite values.
pub(crate) fn format_f64(v: f64) -> String {
    if v.is_nan() {
        "nan".to_string()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        format!("{v:?}")
    }
}

// ---------------------------------------------------------------------------------------
// Reader

/// A scalar type of the PLY header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Debug, Clone)]
struct Property {
    name: String,
    /// `Some(count type)` for a list property.
    list: Option<Scalar>,
    item: Scalar,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BodyFormat {
    Ascii,
    Little,
    Big,
}

struct Header {
    format: BodyFormat,
    elements: Vec<Element>,
    exterior: Option<u32>,
    body_start: usize,
}

fn bad(message: impl Into<String>) -> Error {
    Error::new(ErrorKind::BadFormat, format!("PLY: {}", message.into()))
}

fn parse_header(bytes: &[u8]) -> Result<Header> {
    if !bytes.starts_with(b"ply") {
        return Err(bad("missing the 'ply' magic"));
    }
    let end = find(bytes, b"end_header").ok_or_else(|| bad("no end_header line"))?;
    let mut body_start = end + b"end_header".len();
    if bytes.get(body_start) == Some(&b'\r') {
        body_start += 1;
    }
    if bytes.get(body_start) == Some(&b'\n') {
        body_start += 1;
    }
    let text = std::str::from_utf8(&bytes[..end]).map_err(|_| bad("header is not text"))?;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut exterior = None;
    for (n, line) in text.lines().enumerate().skip(1) {
        let words: Vec<&str> = line.split_whitespace().collect();
        let line_no = n + 1;
        match words.as_slice() {
            [] | ["obj_info", ..] => {}
            ["comment", key, value, ..] if *key == EXTERIOR_COMMENT => {
                exterior = Some(
                    value
                        .parse()
                        .map_err(|_| bad(format!("line {line_no}: bad exterior label {value}")))?,
                );
            }
            ["comment", ..] => {}
            ["format", f, _version] => {
                format = Some(match *f {
                    "ascii" => BodyFormat::Ascii,
                    "binary_little_endian" => BodyFormat::Little,
                    "binary_big_endian" => BodyFormat::Big,
                    _ => return Err(bad(format!("line {line_no}: unknown format {f}"))),
                });
            }
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count
                    .parse()
                    .map_err(|_| bad(format!("line {line_no}: bad element count {count}")))?,
                properties: Vec::new(),
            }),
            ["property", "list", count, item, name] => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| bad(format!("line {line_no}: property before element")))?;
                let scalar = |s: &str| {
                    Scalar::parse(s).ok_or_else(|| bad(format!("line {line_no}: unknown type {s}")))
                };
                element.properties.push(Property {
                    name: name.to_string(),
                    list: Some(scalar(count)?),
                    item: scalar(item)?,
                });
            }
            ["property", ty, name] => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| bad(format!("line {line_no}: property before element")))?;
                element.properties.push(Property {
                    name: name.to_string(),
                    list: None,
                    item: Scalar::parse(ty)
                        .ok_or_else(|| bad(format!("line {line_no}: unknown type {ty}")))?,
                });
            }
            _ => return Err(bad(format!("line {line_no}: cannot parse {line:?}"))),
        }
    }
    Ok(Header {
        format: format.ok_or_else(|| bad("no format line"))?,
        elements,
        exterior,
        body_start,
    })
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

/// The values of one element, property by property (lists flattened with offsets).
struct Columns {
    /// Per property: for a scalar, one value per row; for a list, the concatenated items.
    values: Vec<Vec<f64>>,
    /// Per property: row offsets into `values` for a list, empty for a scalar.
    offsets: Vec<Vec<u32>>,
}

impl Columns {
    fn list(&self, p: usize, row: usize) -> &[f64] {
        let o = &self.offsets[p];
        &self.values[p][o[row] as usize..o[row + 1] as usize]
    }
}

/// Reads scalars from the body in any encoding.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    format: BodyFormat,
}

impl Cursor<'_> {
    fn truncated() -> Error {
        Error::new(
            ErrorKind::Truncated,
            "PLY: the file ends before its announced data",
        )
    }

    fn next(&mut self, ty: Scalar) -> Result<f64> {
        if self.format == BodyFormat::Ascii {
            return self.next_token();
        }
        let n = ty.size();
        let raw = self
            .bytes
            .get(self.pos..self.pos + n)
            .ok_or_else(Self::truncated)?;
        self.pos += n;
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(raw);
        if self.format == BodyFormat::Big {
            b[..n].reverse();
        }
        Ok(match ty {
            Scalar::I8 => f64::from(b[0] as i8),
            Scalar::U8 => f64::from(b[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F64 => f64::from_le_bytes(b),
        })
    }

    fn next_token(&mut self) -> Result<f64> {
        let bytes = self.bytes;
        while self.pos < bytes.len() && bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < bytes.len() && !bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(Self::truncated());
        }
        let token = std::str::from_utf8(&bytes[start..self.pos]).unwrap_or("?");
        token
            .parse::<f64>()
            .map_err(|_| bad(format!("bad number {token:?} at byte {start}")))
    }
}

fn read_element(cursor: &mut Cursor, element: &Element) -> Result<Columns> {
    let np = element.properties.len();
    let mut cols = Columns {
        values: vec![Vec::new(); np],
        offsets: vec![Vec::new(); np],
    };
    for (p, prop) in element.properties.iter().enumerate() {
        if prop.list.is_some() {
            cols.offsets[p].push(0);
        } else {
            cols.values[p].reserve(element.count);
        }
    }
    for _ in 0..element.count {
        for (p, prop) in element.properties.iter().enumerate() {
            match prop.list {
                None => {
                    let v = cursor.next(prop.item)?;
                    cols.values[p].push(v);
                }
                Some(count_type) => {
                    let count = cursor.next(count_type)?;
                    if !(0.0..=1e9).contains(&count) || count.fract() != 0.0 {
                        return Err(bad(format!(
                            "element {}: bad list length {count}",
                            element.name
                        )));
                    }
                    for _ in 0..count as usize {
                        let v = cursor.next(prop.item)?;
                        cols.values[p].push(v);
                    }
                    cols.offsets[p].push(cols.values[p].len() as u32);
                }
            }
        }
    }
    Ok(cols)
}

fn index(value: f64, what: &str) -> Result<u32> {
    if value >= 0.0 && value <= f64::from(u32::MAX) && value.fract() == 0.0 {
        Ok(value as u32)
    } else {
        Err(bad(format!("{what} {value} is not a valid index or label")))
    }
}

fn property_index(element: &Element, names: &[&str]) -> Option<usize> {
    element
        .properties
        .iter()
        .position(|p| names.contains(&p.name.as_str()))
}

/// The index of the scalar (non-list) property named one of `names`; a list property of
/// that name is an error (its values could not be read one per row).
fn scalar_property(element: &Element, names: &[&str]) -> Result<Option<usize>> {
    match property_index(element, names) {
        Some(p) if element.properties[p].list.is_some() => Err(bad(format!(
            "element {}: property {} is a list, a scalar is expected",
            element.name, element.properties[p].name
        ))),
        found => Ok(found),
    }
}

/// The fewest bytes one row of `element` can take in `format`: the sizes of its scalars
/// and list counts in binary; in ASCII one character and one separator per value.
fn min_row_bytes(element: &Element, format: BodyFormat) -> u64 {
    element
        .properties
        .iter()
        .map(|p| match format {
            BodyFormat::Ascii => 2,
            _ => p.list.unwrap_or(p.item).size() as u64,
        })
        .sum()
}

/// Checks, before anything is allocated, that the body (`available` bytes after the
/// header) can hold the rows the header announces: a header announcing more rows than the
/// file could hold is [`ErrorKind::Truncated`], an element with rows but no property
/// [`ErrorKind::BadFormat`].
fn check_announced_sizes(header: &Header, available: u64) -> Result<()> {
    let mut needed = 0u64;
    for element in &header.elements {
        if element.count > 0 && element.properties.is_empty() {
            return Err(bad(format!(
                "element {} announces {} rows but has no property",
                element.name, element.count
            )));
        }
        let row = min_row_bytes(element, header.format);
        needed = (element.count as u64)
            .checked_mul(row)
            .and_then(|b| b.checked_add(needed))
            .ok_or_else(|| announced_too_much(element, row, available))?;
        // The last ASCII value needs no separator after it.
        let slack = u64::from(header.format == BodyFormat::Ascii);
        if needed > available + slack {
            return Err(announced_too_much(element, row, available));
        }
    }
    Ok(())
}

fn announced_too_much(element: &Element, row: u64, available: u64) -> Error {
    Error::new(
        ErrorKind::Truncated,
        format!(
            "PLY: element {} announces {} rows of at least {row} bytes each, more than the \
             {available} bytes after the header hold",
            element.name, element.count
        ),
    )
}

/// Checks that nothing but (ASCII) whitespace follows the last announced element.
fn check_no_trailing_data(cursor: &Cursor) -> Result<()> {
    let rest = &cursor.bytes[cursor.pos.min(cursor.bytes.len())..];
    let extra = match cursor.format {
        BodyFormat::Ascii => rest.iter().filter(|b| !b.is_ascii_whitespace()).count(),
        _ => rest.len(),
    };
    if extra == 0 {
        Ok(())
    } else {
        Err(bad(format!(
            "{} bytes of data follow the elements the header announces (at byte {})",
            rest.len(),
            cursor.pos
        )))
    }
}

/// Reads a PLY cell-complex file.
pub fn read_ply(path: &Path) -> Result<TissueMesh> {
    read_ply_with_properties(path).map(|(mesh, _)| mesh)
}

/// Reads a PLY cell-complex file with its volume properties other than `label` and
/// `face_index` (NaN values are treated as missing).
pub fn read_ply_with_properties(path: &Path) -> Result<(TissueMesh, CellProperties)> {
    let bytes = std::fs::read(path).map_err(|e| io_error(path, &e))?;
    parse_ply(&bytes).map_err(|e| Error::new(e.kind, format!("{}: {}", path.display(), e.message)))
}

/// Parses PLY bytes (see [`read_ply_with_properties`]).
pub fn parse_ply(bytes: &[u8]) -> Result<(TissueMesh, CellProperties)> {
    let header = parse_header(bytes)?;
    check_announced_sizes(
        &header,
        bytes.len().saturating_sub(header.body_start) as u64,
    )?;
    let mut cursor = Cursor {
        bytes,
        pos: header.body_start,
        format: header.format,
    };
    let mut data: Vec<(Element, Columns)> = Vec::new();
    for element in &header.elements {
        let cols = read_element(&mut cursor, element)?;
        data.push((element.clone(), cols));
    }
    check_no_trailing_data(&cursor)?;
    let get = |name: &str| data.iter().find(|(e, _)| e.name == name);
    let (ve, vc) = get("vertex").ok_or_else(|| bad("no vertex element"))?;
    let (fe, fc) = get("face").ok_or_else(|| bad("no face element"))?;
    let coord =
        |n: &str| scalar_property(ve, &[n])?.ok_or_else(|| bad(format!("vertex has no {n}")));
    let (x, y, z) = (coord("x")?, coord("y")?, coord("z")?);
    let vertices: Vec<[f64; 3]> = (0..ve.count)
        .map(|i| [vc.values[x][i], vc.values[y][i], vc.values[z][i]])
        .collect();
    let vi = property_index(fe, &["vertex_index", "vertex_indices"])
        .filter(|&p| fe.properties[p].list.is_some())
        .ok_or_else(|| bad("face has no vertex_index list"))?;
    let labels = match (
        scalar_property(fe, &["label_a"])?,
        scalar_property(fe, &["label_b"])?,
    ) {
        (Some(a), Some(b)) => Some((a, b)),
        _ => None,
    };
    let volumes = get("volume");
    let mut properties = CellProperties::new();
    let mut volume_labels = Vec::new();
    if let Some((vol, vcols)) = volumes {
        let li = scalar_property(vol, &["label"])?;
        volume_labels = (0..vol.count)
            .map(|i| match li {
                Some(li) => index(vcols.values[li][i], "volume label"),
                None => Ok(i as u32),
            })
            .collect::<Result<_>>()?;
        for (p, prop) in vol.properties.iter().enumerate() {
            if prop.list.is_some() || Some(p) == li || validate_name(&prop.name).is_err() {
                continue;
            }
            let values = volume_labels
                .iter()
                .zip(&vcols.values[p])
                .filter(|(_, v)| !v.is_nan())
                .map(|(&l, &v)| (l, v));
            properties.set_all(&prop.name, values)?;
        }
    }
    let exterior = header
        .exterior
        .unwrap_or_else(|| infer_exterior(&volume_labels));
    let face_cells: Vec<[u32; 2]> = match labels {
        Some((a, b)) => (0..fe.count)
            .map(|f| {
                Ok([
                    index(fc.values[a][f], "label_a")?,
                    index(fc.values[b][f], "label_b")?,
                ])
            })
            .collect::<Result<_>>()?,
        None => {
            let (vol, vcols) = volumes.ok_or_else(|| {
                bad("faces carry no label_a/label_b and there is no volume element")
            })?;
            face_cells_from_volumes(vol, vcols, &volume_labels, fe.count, exterior)?
        }
    };
    let mut triangles = Vec::with_capacity(fe.count);
    let mut cells = Vec::with_capacity(fe.count);
    for (f, &pair) in face_cells.iter().enumerate() {
        let corners = fc.list(vi, f);
        if corners.len() < 3 {
            return Err(bad(format!("face {f} has {} vertices", corners.len())));
        }
        let first = index(corners[0], "vertex index")?;
        for k in 1..corners.len() - 1 {
            triangles.push([
                first,
                index(corners[k], "vertex index")?,
                index(corners[k + 1], "vertex index")?,
            ]);
            cells.push(pair);
        }
    }
    let mut mesh = TissueMesh::from_arrays(vertices, triangles, cells, exterior)
        .map_err(|e| bad(e.message))?;
    if labels.is_none() {
        mesh.orient_cells()?;
    }
    Ok((mesh, properties))
}

/// The exterior of a file without the comment: 1, else 0, else the largest label + 1.
fn infer_exterior(volume_labels: &[u32]) -> u32 {
    for candidate in [1, 0] {
        if !volume_labels.contains(&candidate) {
            return candidate;
        }
    }
    volume_labels
        .iter()
        .max()
        .map_or(1, |m| m.saturating_add(1))
}

/// Face label pairs from the volumes' face lists (original `cellcomplex` files).
fn face_cells_from_volumes(
    vol: &Element,
    vcols: &Columns,
    volume_labels: &[u32],
    faces: usize,
    exterior: u32,
) -> Result<Vec<[u32; 2]>> {
    let fi = property_index(vol, &["face_index"])
        .filter(|&p| vol.properties[p].list.is_some())
        .ok_or_else(|| bad("volume has no face_index list"))?;
    // 0-based in `save_ply_property_topomesh` files; signed 1-based (sign = orientation)
    // in the "oriented" `save_ply_cellcomplex_topomesh` (Sainsbury 2015) files. Every face
    // belongs to a volume, so 0-based lists contain 0 and 1-based lists do not.
    let all = &vcols.values[fi];
    let one_based = !all.contains(&0.0);
    let mut pairs = vec![[exterior, exterior]; faces];
    let mut seen = vec![0u8; faces];
    for (v, &label) in volume_labels.iter().enumerate() {
        for &f in vcols.list(fi, v) {
            let f = index(f.abs(), "face index")? as usize;
            if one_based && f == 0 {
                return Err(bad(format!(
                    "volume {label} lists face 0 in a 1-based list"
                )));
            }
            let f = if one_based { f - 1 } else { f };
            if f >= faces {
                return Err(bad(format!("volume {label} lists face {f} of {faces}")));
            }
            if seen[f] >= 2 {
                return Err(bad(format!("face {f} belongs to more than two volumes")));
            }
            pairs[f][usize::from(seen[f])] = label;
            seen[f] += 1;
        }
    }
    if let Some(f) = seen.iter().position(|&s| s == 0) {
        return Err(bad(format!("face {f} belongs to no volume")));
    }
    Ok(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::test_meshes::two_cubes;

    fn roundtrip(encoding: Encoding) {
        let mut mesh = two_cubes();
        mesh.vertices[4][1] += 1.0 / 3.0; // a coordinate that needs all 17 digits
        let mut props = CellProperties::new();
        props.set("growth", 2, 0.125).unwrap();
        props.set("growth", 3, -1e-300).unwrap();
        props.set("only_two", 2, 7.0).unwrap();
        let mut bytes = Vec::new();
        write_ply(&mesh, Some(&props), encoding, &mut bytes).unwrap();
        let (read, read_props) = parse_ply(&bytes).unwrap();
        assert_eq!(read, mesh);
        assert_eq!(read_props, props);
    }

    #[test]
    fn binary_and_ascii_roundtrip_exactly() {
        roundtrip(Encoding::BinaryLittleEndian);
        roundtrip(Encoding::Ascii);
    }

    #[test]
    fn truncated_and_malformed_files_are_reported() {
        let mut bytes = Vec::new();
        write_ply(&two_cubes(), None, Encoding::BinaryLittleEndian, &mut bytes).unwrap();
        let e = parse_ply(&bytes[..bytes.len() - 3]).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Truncated);
        let e = parse_ply(b"plx\n").unwrap_err();
        assert_eq!(e.kind, ErrorKind::BadFormat);
        let e =
            parse_ply(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n")
                .unwrap_err();
        assert_eq!(e.kind, ErrorKind::BadFormat);
    }

    /// An original cellcomplex file: float coordinates, unoriented faces without labels,
    /// edges with face lists and lengths, volumes with face lists (here: a unit tetrahedron
    /// of cell 7, faces in arbitrary vertex order).
    #[test]
    fn reads_original_cellcomplex_files() {
        let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
            property float z\nelement face 4\nproperty list int int vertex_index\n\
            element edge 6\nproperty int source\nproperty int target\n\
            property list int int face_index\nproperty float length\n\
            element volume 1\nproperty list int int face_index\nproperty int label\nend_header\n\
            0 0 0\n1 0 0\n0 1 0\n0 0 1\n\
            3 0 1 2\n3 0 1 3\n3 1 2 3\n3 0 2 3\n\
            0 1 2 0 1 1\n0 2 2 0 3 1\n0 3 2 1 3 1\n1 2 2 0 2 1.41\n1 3 2 1 2 1.41\n2 3 2 2 3 1.41\n\
            4 0 1 2 3 7\n";
        let (mesh, props) = parse_ply(text.as_bytes()).unwrap();
        assert!(props.is_empty());
        assert_eq!(mesh.exterior, 1);
        assert_eq!(mesh.triangles.len(), 4);
        assert!(mesh.triangle_cells.iter().all(|&p| p == [7, 1]));
        crate::mesh::invariants::check(&mesh).unwrap();
    }

    /// The "oriented" Sainsbury variant: signed 1-based volume face lists (here two
    /// tetrahedra 3 and 4 sharing face 2, faces in arbitrary order, no edge face lists).
    #[test]
    fn reads_signed_one_based_volume_face_lists() {
        let text = "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\n\
            property float z\nelement face 7\nproperty list int int vertex_index\n\
            element edge 0\nproperty int source\nproperty int target\n\
            element volume 2\nproperty list int int face_index\nproperty int label\nend_header\n\
            0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 1 1\n\
            3 0 1 2\n3 0 1 3\n3 1 2 3\n3 0 2 3\n3 1 2 4\n3 2 3 4\n3 1 3 4\n\
            4 -1 2 3 -4 3\n4 -3 5 6 -7 4\n";
        let (mesh, _) = parse_ply(text.as_bytes()).unwrap();
        assert_eq!(mesh.exterior, 1);
        assert_eq!(mesh.triangle_cells[2], [3, 4]);
        crate::mesh::invariants::check(&mesh).unwrap();
        let topo = mesh.topology();
        assert_eq!(topo.walls, vec![[3, 1], [3, 4], [4, 1]]);
    }
}
