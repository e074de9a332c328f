//! The quality estimators of the paper (§2.3.4) and two more, the voxelization of closed
//! cell surfaces, and the report (table, JSON, SVG spider plot).
//!
//! [`compute`] measures a [`TissueMesh`] against its label image and the image's analysis
//! records; [`compute_intrinsic`] measures the estimators that need no image, so external
//! meshes are measured with the same code. Every score is in [0, 1], higher is better.
//! Each estimator's doc (in [`intrinsic`], [`shape`], [`compare`]) says where it follows
//! the reference code, the paper, or departs from both to fix a bug.

mod compare;
mod intrinsic;
pub mod report;
mod shape;
mod topology;
pub mod voxelize;
pub mod walls;

// Test and benchmark fixtures, public only so that the integration tests and examples
// (which see the public items alone) can use them: hidden from the docs, not API, not
// covered by semver. See the module's doc and ARCHITECTURE.md.
#[doc(hidden)]
pub mod blocks;
#[cfg(test)]
mod tests;

use std::time::Instant;

use crate::analysis::{CellStats, Corner};
use crate::image::LabelVolume;
use crate::mesh::TissueMesh;
use crate::{Error, Result};

use topology::MeshTopology;

/// One quality estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Estimator {
    /// Cell volume over convex hull volume (prior global geometry).
    CellConvexity,
    /// Cell angles at surface junctions (prior local geometry).
    EpidermisCellAngle,
    /// Share of cell corners where too many cells meet, from 1 (prior topology).
    CellCliques,
    /// Voxel overlap of the voxelized mesh with the image (image global geometry).
    ImageAccuracy,
    /// Distance of image corners to mesh corners (image local geometry).
    VertexDistance,
    /// Jaccard index of the cell adjacency pairs (image topology).
    Cell2Adjacency,
    /// Spread of the triangle areas (intrinsic global geometry).
    TriangleAreaDeviation,
    /// Sine eccentricity of the triangles (intrinsic local geometry).
    TriangleEccentricity,
    /// Valence of the wall-interior vertices versus 6 (intrinsic topology).
    VertexValence,
    /// Triangles per cell versus 152 (complexity).
    MeshComplexity,
    /// Relative cell volume error versus the image.
    CellVolumeError,
    /// Jaccard index of the corner 4-tuples.
    Cell4Adjacency,
}

impl Estimator {
    /// All twelve estimators, the paper's ten first.
    pub const ALL: [Estimator; 12] = [
        Estimator::CellConvexity,
        Estimator::EpidermisCellAngle,
        Estimator::CellCliques,
        Estimator::ImageAccuracy,
        Estimator::VertexDistance,
        Estimator::Cell2Adjacency,
        Estimator::TriangleAreaDeviation,
        Estimator::TriangleEccentricity,
        Estimator::VertexValence,
        Estimator::MeshComplexity,
        Estimator::CellVolumeError,
        Estimator::Cell4Adjacency,
    ];

    /// The paper's ten estimators (the axes of the spider plot, the mean and min).
    pub const TEN: [Estimator; 10] = [
        Estimator::CellConvexity,
        Estimator::EpidermisCellAngle,
        Estimator::CellCliques,
        Estimator::ImageAccuracy,
        Estimator::VertexDistance,
        Estimator::Cell2Adjacency,
        Estimator::TriangleAreaDeviation,
        Estimator::TriangleEccentricity,
        Estimator::VertexValence,
        Estimator::MeshComplexity,
    ];

    /// The snake-case key (JSON, CLI).
    pub fn key(self) -> &'static str {
        match self {
            Estimator::CellConvexity => "cell_convexity",
            Estimator::EpidermisCellAngle => "epidermis_cell_angle",
            Estimator::CellCliques => "cell_cliques",
            Estimator::ImageAccuracy => "image_accuracy",
            Estimator::VertexDistance => "vertex_distance",
            Estimator::Cell2Adjacency => "cell_2_adjacency",
            Estimator::TriangleAreaDeviation => "triangle_area_deviation",
            Estimator::TriangleEccentricity => "triangle_eccentricity",
            Estimator::VertexValence => "vertex_valence",
            Estimator::MeshComplexity => "mesh_complexity",
            Estimator::CellVolumeError => "cell_volume_error",
            Estimator::Cell4Adjacency => "cell_4_adjacency",
        }
    }

    /// The human-readable name (table, plot).
    pub fn name(self) -> &'static str {
        match self {
            Estimator::CellConvexity => "Cell convexity",
            Estimator::EpidermisCellAngle => "Epidermis cell angle",
            Estimator::CellCliques => "Cell cliques",
            Estimator::ImageAccuracy => "Image accuracy",
            Estimator::VertexDistance => "Vertex distance",
            Estimator::Cell2Adjacency => "Cell 2-adjacency",
            Estimator::TriangleAreaDeviation => "Triangle area deviation",
            Estimator::TriangleEccentricity => "Triangle eccentricity",
            Estimator::VertexValence => "Vertex valence",
            Estimator::MeshComplexity => "Mesh complexity",
            Estimator::CellVolumeError => "Cell volume error",
            Estimator::Cell4Adjacency => "Cell 4-adjacency",
        }
    }

    /// The estimator of a key, if any.
    pub fn from_key(key: &str) -> Option<Estimator> {
        Estimator::ALL.into_iter().find(|e| e.key() == key)
    }

    /// Whether the estimator needs the image (or its analysis).
    pub fn needs_image(self) -> bool {
        matches!(
            self,
            Estimator::ImageAccuracy
                | Estimator::VertexDistance
                | Estimator::Cell2Adjacency
                | Estimator::CellVolumeError
                | Estimator::Cell4Adjacency
        )
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Values of a per-cell estimator: `values[i]` belongs to cell `labels[i]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CellValues {
    /// Cell labels, ascending.
    pub labels: Vec<u32>,
    /// One score per cell, in [0, 1].
    pub values: Vec<f64>,
}

/// Parameters of the estimators (the reference defaults).
#[derive(Debug, Clone, PartialEq)]
pub struct QualityOptions {
    /// Distance (µm) below which the vertex distance scores 1: √3/4, the diagonal of a
    /// 0.25 µm voxel.
    pub vertex_distance_scale: f64,
    /// Triangles per cell for a mesh complexity of 1: 152 (a good triangulation of the
    /// truncated octahedron).
    pub complexity_target: f64,
}

impl Default for QualityOptions {
    fn default() -> Self {
        QualityOptions {
            vertex_distance_scale: 3f64.sqrt() / 4.0,
            complexity_target: 152.0,
        }
    }
}

/// The records of the image analysis the image estimators read.
#[derive(Debug, Clone, Copy)]
pub struct ImageReference<'a> {
    /// Per-cell statistics (voxel counts and volumes).
    pub cells: &'a [CellStats],
    /// The cell corners (label 4-tuples with positions in µm).
    pub corners: &'a [Corner],
}

/// Quality measures of one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Quality {
    /// Score of each estimator (index = [`Estimator`] order, see [`Quality::get`]);
    /// `None` when not computed (image estimators without an image).
    pub values: [Option<f64>; 12],
    /// Per-cell values of the per-cell estimators that were computed.
    pub per_cell: Vec<(Estimator, CellValues)>,
    /// Mean of the computed estimators among the ten.
    pub mean: f64,
    /// Minimum of the computed estimators among the ten.
    pub min: f64,
    /// Number of triangles of the mesh.
    pub triangles: usize,
    /// Number of cells of the mesh.
    pub cells: usize,
    /// Wall-clock seconds spent computing.
    pub seconds: f64,
    /// Voxels claimed by more than one cell in the voxelization (0 for a valid mesh).
    pub overlap_voxels: u64,
}

impl Quality {
    /// The score of `estimator`, if computed.
    pub fn get(&self, estimator: Estimator) -> Option<f64> {
        self.values[estimator.index()]
    }

    /// The per-cell values of `estimator`, if it is per cell and was computed.
    pub fn cell_values(&self, estimator: Estimator) -> Option<&CellValues> {
        self.per_cell
            .iter()
            .find(|(e, _)| *e == estimator)
            .map(|(_, v)| v)
    }

    /// Whether all ten estimators were computed (so `mean` and `min` are the paper's).
    pub fn complete(&self) -> bool {
        Estimator::TEN.iter().all(|e| self.get(*e).is_some())
    }

    fn set(&mut self, estimator: Estimator, value: f64) {
        self.values[estimator.index()] = Some(value);
    }

    fn finish(&mut self, start: Instant) {
        let ten: Vec<f64> = Estimator::TEN.iter().filter_map(|e| self.get(*e)).collect();
        self.mean = ten.iter().sum::<f64>() / ten.len().max(1) as f64;
        self.min = ten.iter().copied().fold(f64::INFINITY, f64::min);
        if ten.is_empty() {
            self.min = 0.0;
        }
        self.per_cell.sort_by_key(|(e, _)| *e);
        self.seconds = start.elapsed().as_secs_f64();
    }
}

/// The estimators that need no image: cell convexity, epidermis cell angle, cell
/// cliques, triangle area deviation, triangle eccentricity, vertex valence, mesh
/// complexity.
pub fn compute_intrinsic(mesh: &TissueMesh, options: &QualityOptions) -> Result<Quality> {
    let start = Instant::now();
    let topology = MeshTopology::new(mesh)?;
    let (mut quality, _) = intrinsic_part(mesh, &topology, options);
    quality.finish(start);
    Ok(quality)
}

/// All twelve estimators of `mesh` against `image` and its analysis records `reference`
/// (the image background is the mesh exterior).
pub fn compute_with_reference(
    mesh: &TissueMesh,
    image: &LabelVolume,
    reference: ImageReference<'_>,
    options: &QualityOptions,
) -> Result<Quality> {
    let start = Instant::now();
    if mesh.exterior != image.background() {
        return Err(Error::invalid(format!(
            "mesh exterior label {} differs from the image background {}",
            mesh.exterior,
            image.background()
        )));
    }
    let topology = MeshTopology::new(mesh)?;
    let (mut quality, volumes) = intrinsic_part(mesh, &topology, options);
    let voxels = voxelize::voxelize_with(mesh, &topology, image.shape(), image.voxel_size())?;
    let (accuracy, per_cell, _) =
        compare::image_accuracy(&topology, image, reference.cells, &voxels);
    quality.set(Estimator::ImageAccuracy, accuracy);
    quality.per_cell.push((Estimator::ImageAccuracy, per_cell));
    quality.overlap_voxels = voxels.overlap_voxels;
    let corners = topology.corners();
    let (distance, _) = compare::vertex_distance(
        mesh,
        &corners,
        reference.corners,
        options.vertex_distance_scale,
    );
    quality.set(Estimator::VertexDistance, distance);
    let (two, four) = compare::cell_adjacency(&corners, reference.corners);
    quality.set(Estimator::Cell2Adjacency, two);
    quality.set(Estimator::Cell4Adjacency, four);
    let (volume_error, per_cell) = compare::cell_volume_error(&topology, &volumes, reference.cells);
    quality.set(Estimator::CellVolumeError, volume_error);
    quality
        .per_cell
        .push((Estimator::CellVolumeError, per_cell));
    quality.finish(start);
    Ok(quality)
}

/// The image-free estimators, and the cell volumes for the image part.
fn intrinsic_part(
    mesh: &TissueMesh,
    topology: &MeshTopology,
    options: &QualityOptions,
) -> (Quality, Vec<f64>) {
    let mut q = Quality {
        values: [None; 12],
        per_cell: Vec::new(),
        mean: 0.0,
        min: 0.0,
        triangles: mesh.triangles.len(),
        cells: topology.cells().len(),
        seconds: 0.0,
        overlap_voxels: 0,
    };
    let volumes = shape::cell_volumes(mesh, topology);
    let (convexity, per_cell) = shape::cell_convexity(mesh, topology, &volumes);
    q.set(Estimator::CellConvexity, convexity);
    q.per_cell.push((Estimator::CellConvexity, per_cell));
    let (angle, per_cell) = shape::epidermis_cell_angle(mesh, topology);
    q.set(Estimator::EpidermisCellAngle, angle);
    q.per_cell.push((Estimator::EpidermisCellAngle, per_cell));
    q.set(Estimator::CellCliques, shape::cell_cliques(topology));
    q.set(
        Estimator::TriangleAreaDeviation,
        intrinsic::triangle_area_deviation(mesh),
    );
    q.set(
        Estimator::TriangleEccentricity,
        intrinsic::triangle_eccentricity(mesh),
    );
    q.set(
        Estimator::VertexValence,
        intrinsic::vertex_valence(topology),
    );
    q.set(
        Estimator::MeshComplexity,
        intrinsic::mesh_complexity(topology, options.complexity_target),
    );
    (q, volumes)
}
