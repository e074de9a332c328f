// The IDRA baselines of Table 1 ("interfaces of Delaunay refinement tetrahedra"): a
// tetrahedral mesh of the label image, keeping the triangles between tetrahedra of
// different labels (and against the exterior) as a tissue mesh with two labels per
// triangle. Both read the label volume through the C API (dracostem_image_copy_labels), so
// they mesh exactly the image the library meshes.
#pragma once

#include "harness.hpp"

#include <string>

namespace harness {

/// The sizes of a baseline, in µm, all derived from one target edge length h.
struct BaselineSizes {
    double edge = 1.2;  // h: CGAL facet size, TetGen sampling step
    double facet_distance() const { return edge / 3.0; }
    double cell_size() const { return edge * 10.0 / 3.0; }
};

/// The target edge length for an image: 0.207 · (median cell volume)^(1/3), which gives the
/// issue's p194-t2 figures (facet size 1.2 µm, distance 0.4 µm, cell size 4 µm) and about
/// the paper's 152 triangles per cell on any tissue.
BaselineSizes baseline_sizes(const dracostem_tissue *tissue);

/// What a baseline made, with its own figures.
struct BaselineMesh {
    MeshArrays arrays;
    std::string details;  // counts of the intermediate tetrahedral mesh, for the report
};

/// IDRA (CGAL): CGAL Mesh_3 on the labelled image (Labeled_mesh_domain_3, facet angle 30°,
/// facet size h, facet distance h/3, cell radius-edge ratio 3, cell size 10h/3, no
/// optimisers: reproducible), the facets between different subdomains kept.
BaselineMesh idra_cgal(const dracostem_image *image, const BaselineSizes &sizes);

/// IDRA (TetGen): TetGen's Delaunay refinement (-pq1.4, libtet in this test binary only:
/// TetGen is AGPL) of a jittered grid of step h over the tissue and one step around it,
/// inside a box; every tetrahedron labelled by the voxel nearest its centroid; the faces
/// between differently labelled tetrahedra kept.
BaselineMesh idra_tetgen(const dracostem_image *image, const BaselineSizes &sizes);

/// The labels of an image through the C API (uint32).
std::vector<std::uint32_t> image_labels_u32(const dracostem_image *image);

}  // namespace harness
