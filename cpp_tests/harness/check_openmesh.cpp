// Cross-check with OpenMesh: every cell's closed surface of a mesh is loaded into an
// OpenMesh TriMesh (double precision) through its add_face API, which refuses what a
// half-edge mesh cannot hold (complex edges and vertices). Where OpenMesh holds the cell as
// a closed 2-manifold, its vertex valences, triangle areas, edge lengths, angles and the
// cell's surface area must equal what the library reports through the C API (relative
// error <= 1e-9), and OpenMesh's manifoldness and boundary verdict must agree with the
// library's closure defects (open edges, pinched edges and vertices) for every cell.
#include "checks.hpp"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

namespace harness {
namespace {

struct DoubleTraits : OpenMesh::DefaultTraits {
    typedef OpenMesh::Vec3d Point;
    typedef OpenMesh::Vec3d Normal;
};
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<DoubleTraits>;

struct Worst {
    double error = 0;
    std::string where;
    void update(double a, double b, const std::string &w) {
        const double e = std::fabs(a - b) / std::max({std::fabs(a), std::fabs(b), 1e-300});
        if (e > error) error = e, where = w;
    }
};

}  // namespace

int check_openmesh(const std::string &dump, bool expect_manifold) {
    // add_face explains each refusal on omerr; the refusals are counted below instead.
    omerr().disable();
    const MeshArrays arrays = read_dump(dump);
    Options options = make_options();
    Mesh mesh = mesh_from(arrays, options.get());
    const LibraryMeasures lib = library_measures(mesh.get());
    const std::vector<CellSurface> cells = cell_surfaces(arrays);
    Failures failures("openmesh " + dump);
    const double tol = 1e-9;

    if (cells.size() != lib.cell_labels.size()) {
        failures.add("the library lists " + std::to_string(lib.cell_labels.size()) + " cells, the triangles " +
                     std::to_string(cells.size()));
    }
    std::size_t clean = 0, unclean = 0, compared_vertices = 0, compared_faces = 0, compared_edges = 0;
    Worst worst_area, worst_angle, worst_length, worst_cell_area;
    // For the whole-mesh valence: OpenMesh's neighbours of each vertex over all its cells,
    // and whether every cell around it loaded cleanly.
    std::vector<std::set<std::uint32_t>> neighbours(arrays.vertex_count());
    std::vector<char> vertex_ok(arrays.vertex_count(), 1);

    for (const CellSurface &cell : cells) {
        const long ci = lib.cell_index(cell.label);
        if (ci < 0) {
            failures.add("cell " + std::to_string(cell.label) + " is not among the library's cells");
            continue;
        }
        const std::size_t c = std::size_t(ci);
        // The library's vertex list of this cell must be the one computed here.
        const std::vector<std::uint32_t> lib_vertices(lib.surface_vertices.begin() + lib.surface_offsets[c],
                                                      lib.surface_vertices.begin() + lib.surface_offsets[c + 1]);
        if (lib_vertices != cell.vertices) {
            failures.add("cell " + std::to_string(cell.label) + ": the library lists " +
                         std::to_string(lib_vertices.size()) + " surface vertices, its triangles have " +
                         std::to_string(cell.vertices.size()));
            continue;
        }
        TriMesh om;
        std::map<std::uint32_t, TriMesh::VertexHandle> handle;
        std::vector<std::uint32_t> global(cell.vertices.size());
        for (std::size_t i = 0; i < cell.vertices.size(); ++i) {
            const auto p = arrays.point(cell.vertices[i]);
            handle[cell.vertices[i]] = om.add_vertex(TriMesh::Point(p[0], p[1], p[2]));
            global[i] = cell.vertices[i];
        }
        std::vector<std::uint32_t> face_triangle;  // mesh triangle of each OpenMesh face
        std::map<std::uint32_t, std::size_t> incident;  // our count of cell triangles per vertex
        std::size_t refused = 0;
        for (std::size_t k = 0; k < cell.outward.size(); ++k) {
            const auto &t = cell.outward[k];
            for (std::uint32_t v : t) ++incident[v];
            const TriMesh::FaceHandle f = om.add_face(handle[t[0]], handle[t[1]], handle[t[2]]);
            if (!f.is_valid()) {
                ++refused;
            } else {
                face_triangle.push_back(cell.triangles[k]);
            }
        }
        std::size_t boundary_halfedges = 0, fan_mismatch = 0, nonmanifold_vertices = 0;
        for (auto h : om.halfedges()) boundary_halfedges += om.is_boundary(h);
        for (auto v : om.vertices()) {
            std::size_t faces = 0;
            for (auto f : om.vf_range(v)) {
                (void)f;
                ++faces;
            }
            fan_mismatch += faces != incident[global[std::size_t(v.idx())]];
            nonmanifold_vertices += !om.is_manifold(v);
        }
        const bool om_closed_manifold = refused == 0 && boundary_halfedges == 0 && fan_mismatch == 0 &&
                                        nonmanifold_vertices == 0;
        const bool lib_clean = lib.open_edges[c] == 0 && lib.pinched_edges[c] == 0 && lib.pinched_vertices[c] == 0;
        if (om_closed_manifold != lib_clean) {
            std::ostringstream s;
            s << "cell " << cell.label << ": the library reports " << lib.open_edges[c] << " open edges, "
              << lib.pinched_edges[c] << " pinched edges, " << lib.pinched_vertices[c]
              << " pinched vertices, but OpenMesh refused " << refused << " of " << cell.outward.size()
              << " faces and has " << boundary_halfedges << " boundary halfedges, " << nonmanifold_vertices
              << " non-manifold vertices, " << fan_mismatch << " vertices with a partial fan";
            failures.add(s.str());
        }
        if (!lib_clean && expect_manifold) {
            failures.add("cell " + std::to_string(cell.label) + " is not a closed 2-manifold (" +
                         std::to_string(lib.open_edges[c]) + " open edges, " + std::to_string(lib.pinched_edges[c]) +
                         " pinched edges, " + std::to_string(lib.pinched_vertices[c]) + " pinched vertices)");
        }
        if (!om_closed_manifold) {
            ++unclean;
            for (std::uint32_t v : cell.vertices) vertex_ok[v] = 0;
            continue;
        }
        ++clean;
        const std::string where = "cell " + std::to_string(cell.label);
        // Vertex valences in the cell surface.
        for (auto v : om.vertices()) {
            const std::size_t i = std::size_t(v.idx());
            const std::uint32_t lib_valence = lib.surface_valences[lib.surface_offsets[c] + i];
            if (om.valence(v) != lib_valence) {
                failures.add(where + " vertex " + std::to_string(global[i]) + ": OpenMesh valence " +
                             std::to_string(om.valence(v)) + ", library " + std::to_string(lib_valence));
            }
            for (auto w : om.vv_range(v)) neighbours[global[i]].insert(global[std::size_t(w.idx())]);
            ++compared_vertices;
        }
        // Triangle areas and angles; the cell's area.
        double area = 0;
        for (auto f : om.faces()) {
            const std::uint32_t t = face_triangle[std::size_t(f.idx())];
            const double a = om.calc_face_area(f);
            area += a;
            const std::string at = where + " triangle " + std::to_string(t);
            worst_area.update(a, lib.triangle_areas[t], at);
            if (!close_rel(a, lib.triangle_areas[t], tol)) {
                failures.add(at + ": OpenMesh area " + exact(a) + ", library " + exact(lib.triangle_areas[t]));
            }
            for (auto h : om.fh_range(f)) {
                const std::uint32_t v = global[std::size_t(om.to_vertex_handle(h).idx())];
                int k = 0;
                while (k < 3 && arrays.tri[3 * t + std::size_t(k)] != v) ++k;
                if (k == 3) {
                    failures.add(at + ": OpenMesh face corner " + std::to_string(v) + " is not a corner of it");
                    continue;
                }
                // The angle at to_vertex(h) between h and next(h): the face's angle at v.
                const double angle = om.calc_sector_angle(h);
                const double ours = lib.triangle_angles[3 * t + std::size_t(k)];
                worst_angle.update(angle, ours, at);
                if (!close_rel(angle, ours, tol, 1.0)) {
                    failures.add(at + " corner " + std::to_string(v) + ": OpenMesh angle " + exact(angle) +
                                 ", library " + exact(ours));
                }
            }
            ++compared_faces;
        }
        worst_cell_area.update(area, lib.cell_areas[c], where);
        if (!close_rel(area, lib.cell_areas[c], tol)) {
            failures.add(where + ": OpenMesh surface area " + exact(area) + ", library " + exact(lib.cell_areas[c]));
        }
        // Edge lengths.
        for (auto e : om.edges()) {
            const auto h = om.halfedge_handle(e, 0);
            const std::uint32_t a = global[std::size_t(om.from_vertex_handle(h).idx())];
            const std::uint32_t b = global[std::size_t(om.to_vertex_handle(h).idx())];
            const long ei = lib.edge_index(a, b);
            if (ei < 0) {
                failures.add(where + ": OpenMesh edge " + std::to_string(a) + "-" + std::to_string(b) +
                             " is not among the library's edges");
                continue;
            }
            const double length = om.calc_edge_length(e);
            worst_length.update(length, lib.edge_lengths[std::size_t(ei)], where);
            if (!close_rel(length, lib.edge_lengths[std::size_t(ei)], tol)) {
                failures.add(where + " edge " + std::to_string(a) + "-" + std::to_string(b) + ": OpenMesh length " +
                             exact(length) + ", library " + exact(lib.edge_lengths[std::size_t(ei)]));
            }
            ++compared_edges;
        }
    }
    // The whole-mesh valence: the union of a vertex's OpenMesh neighbours over its cells
    // (every triangle bounds at least one cell, so every edge is seen).
    std::size_t compared_valences = 0;
    for (std::size_t v = 0; v < arrays.vertex_count(); ++v) {
        if (!vertex_ok[v] || neighbours[v].empty()) continue;
        ++compared_valences;
        if (neighbours[v].size() != lib.vertex_valences[v]) {
            failures.add("vertex " + std::to_string(v) + ": OpenMesh neighbours over its cells " +
                         std::to_string(neighbours[v].size()) + ", library valence " +
                         std::to_string(lib.vertex_valences[v]));
        }
    }
    if (clean == 0 && expect_manifold) failures.add("no cell could be compared (none is a closed 2-manifold)");
    std::ostringstream summary;
    summary << cells.size() << " cells: " << clean << " closed 2-manifolds compared, " << unclean
            << " open or pinched (the library agrees); " << compared_vertices << " cell-vertex valences, "
            << compared_faces << " triangle areas and " << 3 * compared_faces << " angles, " << compared_edges
            << " edge lengths, " << compared_valences << " whole-mesh valences; worst relative differences: area "
            << worst_area.error << ", angle " << worst_angle.error << ", length " << worst_length.error
            << ", cell area " << worst_cell_area.error;
    return failures.finish(summary.str());
}

}  // namespace harness
