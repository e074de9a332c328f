//! The voxel pass over a [`LabelVolume`](crate::image::LabelVolume): per-cell statistics,
//! walls (label pairs with areas), junction triples and corner 4-tuples from 2×2×2 voxel
//! cubes, layers L1 / L2, stack-margin cells and multi-component labels
//! ([`ImageAdjacency`]). One parallel, deterministic pass.

/// Per-cell statistics measured on the image.
#[derive(Debug, Clone, PartialEq)]
pub struct CellStats {
    /// The cell label.
    pub label: u32,
    /// Number of voxels.
    pub voxel_count: u64,
    /// Volume in µm³ (voxel count × voxel volume).
    pub volume: f64,
    /// Barycenter of the voxel centres, µm.
    pub barycenter: [f64; 3],
    /// 1 for L1 (touches the background), 2 for L2 (neighbour of L1), 0 otherwise.
    pub layer: u8,
    /// Whether the cell comes within the margin distance of an image face.
    pub at_margin: bool,
    /// Number of 6-connected components of the label (1 for a well-formed cell).
    pub components: u32,
}

/// A wall between two labels (one of them may be the background).
#[derive(Debug, Clone, PartialEq)]
pub struct Wall {
    /// The two labels, sorted ascending.
    pub labels: [u32; 2],
    /// Voxel faces between the two labels, counted per axis of the face normal (x, y, z).
    pub face_counts: [u64; 3],
    /// Wall area in µm²: face counts times vy·vz, vz·vx, vx·vy.
    pub area: f64,
}

/// A junction line sample: 3 labels meeting in 2×2×2 voxel cubes.
#[derive(Debug, Clone, PartialEq)]
pub struct Junction {
    /// The three labels, sorted ascending (may include the background).
    pub labels: [u32; 3],
    /// Mean position (µm) of the cube centres where the triple occurs.
    pub position: [f64; 3],
    /// Number of cubes in which the triple occurs.
    pub cubes: u32,
}

/// A cell corner: 4 labels meeting in 2×2×2 voxel cubes.
#[derive(Debug, Clone, PartialEq)]
pub struct Corner {
    /// The four labels, sorted ascending (may include the background).
    pub labels: [u32; 4],
    /// Mean position (µm) of the cube centres where the 4-tuple occurs.
    pub position: [f64; 3],
    /// Number of cubes in which the 4-tuple occurs.
    pub cubes: u32,
}
