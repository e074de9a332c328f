// The cross-checks of the harness: each reads a mesh dump written by the comparison run,
// recreates the mesh through the C API, and compares what the library reports with an
// independent implementation. Each returns the process exit code (0: all agree).
#pragma once

#include "harness.hpp"

#include <string>
#include <vector>

namespace harness {

/// OpenMesh: valences, triangle areas, edge lengths, angles, cell areas, manifoldness
/// (check_openmesh.cpp). With `expect_manifold`, a cell that is not a closed 2-manifold is
/// a failure too.
int check_openmesh(const std::string &dump, bool expect_manifold);

/// CGAL: convex hull volumes, enclosed volumes, self-intersections per cell and over the
/// whole wall mesh against dracostem_mesh_crossing_pairs (check_cgal.cpp).
int check_cgal(const std::string &dump);

/// A point strictly inside each cell's closed surface (CGAL's exact Side_of_triangle_mesh),
/// in the order of the cells' labels; fails naming the cells without one (check_cgal.cpp).
std::vector<std::array<double, 3>> region_points(const MeshArrays &arrays, const std::vector<CellSurface> &cells);

/// FEM-readiness: the mesh as a TetGen PLC (PREFIX.smesh, one region point inside each
/// cell), `tetgen -d` (no intersecting facets), `tetgen -SWITCHES` (default pYq1.4A: a
/// quality tetrahedral mesh keeping every wall triangle as a face, with exactly one region
/// per cell, each region's volume within 1e-6 of the cell's volume) (check_tetgen.cpp).
int check_fem(const std::string &dump, const std::string &prefix, const std::string &tetgen,
              const std::string &switches);

}  // namespace harness
