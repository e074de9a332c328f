// Cross-check with CGAL, and the region points of the FEM check. The second of the two
// CGAL translation units of the harness (the other is idra_cgal.cpp): convex hulls,
// Polygon_mesh_processing volumes and self-intersections, Side_of_triangle_mesh.
//
// - Per cell: the volume of CGAL::convex_hull_3 of its vertices and PMP::volume of its
//   closed surface equal the library's hull volume and enclosed volume (relative 1e-9);
//   PMP::self_intersections of the surface.
// - Whole wall mesh: CGAL 5.5 has no self-intersection test for a non-manifold triangle
//   soup, so the same test as PMP::does_self_intersect (its do_faces_intersect: shared
//   edge -> coplanar overlap, shared vertex -> opposite segment through the other triangle,
//   else triangle-triangle; exact predicates) runs on every pair of triangles whose boxes
//   meet (CGAL::box_self_intersection_d). It must agree with PMP on every cell surface,
//   contain every pair of dracostem_mesh_crossing_pairs, and find nothing exactly when the
//   library reports no crossing.
#include "checks.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

namespace harness {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P = K::Point_3;
using SM = CGAL::Surface_mesh<P>;
namespace PMP = CGAL::Polygon_mesh_processing;

P point(const MeshArrays &a, std::uint32_t v) { return P(a.xyz[3 * v], a.xyz[3 * v + 1], a.xyz[3 * v + 2]); }

/// One cell's surface as a Surface_mesh, face i being cell.outward[i]; true when every
/// face went in and the surface is closed (a closed 2-manifold), false for a pinched or open
/// cell (which a Surface_mesh cannot hold; `sm` is then incomplete).
bool cell_mesh(const MeshArrays &a, const CellSurface &cell, SM &sm) {
    std::map<std::uint32_t, SM::Vertex_index> index;
    for (std::uint32_t v : cell.vertices) index[v] = sm.add_vertex(point(a, v));
    bool ok = true;
    for (const auto &t : cell.outward) {
        ok = ok && sm.add_face(index[t[0]], index[t[1]], index[t[2]]) != SM::null_face();
    }
    return ok && CGAL::is_closed(sm);
}

/// PMP's do_faces_intersect on two triangles of the soup (vertex indices decide what they
/// share, as half-edges do in a mesh).
bool faces_intersect(const MeshArrays &a, std::size_t s, std::size_t t) {
    const std::uint32_t *u = &a.tri[3 * s], *w = &a.tri[3 * t];
    int shared = 0, ui = -1, wi = -1;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            if (u[i] == w[j]) {
                ++shared;
                if (ui < 0) ui = i, wi = j;
            }
        }
    }
    if (shared == 3) return true;  // the same triangle twice
    if (shared == 2) {
        // The shared edge (e0, e1), the opposite corners r (of s) and q (of t).
        std::uint32_t r = 0, q = 0;
        for (int i = 0; i < 3; ++i) {
            if (std::find(w, w + 3, u[i]) == w + 3) r = u[i];
            if (std::find(u, u + 3, w[i]) == u + 3) q = w[i];
        }
        std::uint32_t e[2];
        for (int i = 0, k = 0; i < 3; ++i) {
            if (u[i] != r) e[k++] = u[i];
        }
        return CGAL::coplanar(point(a, e[0]), point(a, e[1]), point(a, r), point(a, q)) &&
               CGAL::coplanar_orientation(point(a, e[0]), point(a, e[1]), point(a, r), point(a, q)) == CGAL::POSITIVE;
    }
    const K::Triangle_3 ts(point(a, u[0]), point(a, u[1]), point(a, u[2]));
    const K::Triangle_3 tt(point(a, w[0]), point(a, w[1]), point(a, w[2]));
    if (shared == 1) {
        const K::Segment_3 ss(point(a, u[(ui + 1) % 3]), point(a, u[(ui + 2) % 3]));
        const K::Segment_3 st(point(a, w[(wi + 1) % 3]), point(a, w[(wi + 2) % 3]));
        return CGAL::do_intersect(ts, st) || CGAL::do_intersect(tt, ss);
    }
    return CGAL::do_intersect(ts, tt);
}

/// Every intersecting pair of triangles of the soup, (lo, hi), sorted.
std::vector<std::pair<std::uint32_t, std::uint32_t>> soup_self_intersections(const MeshArrays &a) {
    using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::size_t>;
    std::vector<Box> boxes;
    boxes.reserve(a.triangle_count());
    for (std::size_t t = 0; t < a.triangle_count(); ++t) {
        const CGAL::Bbox_3 b = point(a, a.tri[3 * t]).bbox() + point(a, a.tri[3 * t + 1]).bbox() +
                               point(a, a.tri[3 * t + 2]).bbox();
        boxes.emplace_back(b, t);
    }
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
    CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), [&](const Box &x, const Box &y) {
        if (faces_intersect(a, x.info(), y.info())) {
            pairs.emplace_back(std::uint32_t(std::min(x.info(), y.info())), std::uint32_t(std::max(x.info(), y.info())));
        }
    });
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    return pairs;
}

int shared_vertices(const MeshArrays &a, std::uint32_t s, std::uint32_t t) {
    int n = 0;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) n += a.tri[3 * s + std::size_t(i)] == a.tri[3 * t + std::size_t(j)];
    }
    return n;
}

std::string pair_text(const MeshArrays &a, std::uint32_t s, std::uint32_t t) {
    std::ostringstream o;
    o << "triangles " << s << " [" << a.cells[2 * s] << "|" << a.cells[2 * s + 1] << "] and " << t << " ["
      << a.cells[2 * t] << "|" << a.cells[2 * t + 1] << "], " << shared_vertices(a, s, t) << " shared vertices";
    return o.str();
}

}  // namespace

int check_cgal(const std::string &dump) {
    const MeshArrays arrays = read_dump(dump);
    Options options = make_options();
    Mesh mesh = mesh_from(arrays, options.get());
    const LibraryMeasures lib = library_measures(mesh.get());
    const std::vector<CellSurface> cells = cell_surfaces(arrays);
    Failures failures("cgal " + dump);
    const double tol = 1e-9;
    double worst_hull = 0, worst_volume = 0;
    std::size_t manifold_cells = 0, rebuilt_cells = 0, cell_pmp_pairs = 0;
    std::set<std::pair<std::uint32_t, std::uint32_t>> pmp_pairs;  // per-cell PMP, manifold cells
    std::set<std::uint32_t> manifold_labels;
    for (const CellSurface &cell : cells) {
        const long ci = lib.cell_index(cell.label);
        if (ci < 0) {
            failures.add("cell " + std::to_string(cell.label) + " is not among the library's cells");
            continue;
        }
        const std::size_t c = std::size_t(ci);
        const std::string where = "cell " + std::to_string(cell.label);
        // Convex hull volume.
        std::vector<P> points;
        for (std::uint32_t v : cell.vertices) points.push_back(point(arrays, v));
        SM hull;
        CGAL::convex_hull_3(points.begin(), points.end(), hull);
        const double hull_volume = hull.number_of_faces() > 0 && CGAL::is_closed(hull) ? PMP::volume(hull) : 0.0;
        worst_hull = std::max(worst_hull, std::fabs(hull_volume - lib.hull_volumes[c]) / std::max(hull_volume, 1e-300));
        if (!close_rel(hull_volume, lib.hull_volumes[c], tol)) {
            failures.add(where + ": CGAL convex hull volume " + exact(hull_volume) + ", library " +
                         exact(lib.hull_volumes[c]));
        }
        // Open and pinched edges, counted here: edges used by an odd number / more than two
        // of the cell's triangles.
        std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
        for (const auto &t : cell.outward) {
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t x = t[std::size_t(k)], y = t[std::size_t((k + 1) % 3)];
                ++uses[{std::min(x, y), std::max(x, y)}];
            }
        }
        std::uint32_t open = 0, pinched = 0;
        for (const auto &[edge, n] : uses) open += n % 2, pinched += n > 2;
        if (open != lib.open_edges[c] || pinched != lib.pinched_edges[c]) {
            failures.add(where + ": " + std::to_string(open) + " open and " + std::to_string(pinched) +
                         " pinched edges counted here, the library reports " + std::to_string(lib.open_edges[c]) +
                         " and " + std::to_string(lib.pinched_edges[c]));
        }
        // Enclosed volume: PMP::volume of the closed 2-manifold surface; for a pinched or
        // open cell, which no Surface_mesh holds, the same sum of CGAL::volume(origin, p, q,
        // r) over its outward triangles that PMP::volume computes.
        SM sm;
        const bool manifold = cell_mesh(arrays, cell, sm);
        const bool lib_clean = lib.open_edges[c] == 0 && lib.pinched_edges[c] == 0 && lib.pinched_vertices[c] == 0;
        if (manifold != lib_clean) {
            failures.add(where + ": CGAL Surface_mesh " + (manifold ? "takes" : "does not take") +
                         " it as a closed 2-manifold, the library reports " + std::to_string(lib.open_edges[c]) +
                         " open edges, " + std::to_string(lib.pinched_edges[c]) + " pinched edges, " +
                         std::to_string(lib.pinched_vertices[c]) + " pinched vertices");
        }
        manifold ? ++manifold_cells : ++rebuilt_cells;
        double volume = 0;
        if (manifold) {
            volume = PMP::volume(sm);
        } else {
            for (const auto &t : cell.outward) {
                volume += CGAL::volume(P(0, 0, 0), point(arrays, t[0]), point(arrays, t[1]),
                                       point(arrays, t[2]));
            }
        }
        worst_volume = std::max(worst_volume, std::fabs(volume - lib.cell_volumes[c]) / std::max(std::fabs(volume), 1e-300));
        if (!close_rel(volume, lib.cell_volumes[c], tol)) {
            failures.add(where + ": " + (manifold ? "PMP::volume " : "CGAL volume sum ") + exact(volume) +
                         ", library " + exact(lib.cell_volumes[c]));
        }
        if (!manifold) continue;
        // PMP's own self-intersection test on the cell surface.
        manifold_labels.insert(cell.label);
        std::vector<std::pair<SM::Face_index, SM::Face_index>> found;
        PMP::self_intersections(sm, std::back_inserter(found));
        if (PMP::does_self_intersect(sm) != !found.empty()) {
            failures.add(where + ": PMP::does_self_intersect disagrees with PMP::self_intersections");
        }
        for (const auto &[f, g] : found) {
            const std::uint32_t s = cell.triangles[std::size_t(f.idx())], t = cell.triangles[std::size_t(g.idx())];
            pmp_pairs.emplace(std::min(s, t), std::max(s, t));
            ++cell_pmp_pairs;
        }
    }
    // The whole wall mesh.
    const auto soup = soup_self_intersections(arrays);
    const std::set<std::pair<std::uint32_t, std::uint32_t>> soup_set(soup.begin(), soup.end());
    // (1) The soup test agrees with PMP on each manifold cell surface.
    auto both_in_cell = [&](std::uint32_t s, std::uint32_t t, std::uint32_t label) {
        auto has = [&](std::uint32_t x) { return arrays.cells[2 * x] == label || arrays.cells[2 * x + 1] == label; };
        return has(s) && has(t);
    };
    for (const auto &p : pmp_pairs) {
        if (!soup_set.count(p)) failures.add("PMP finds " + pair_text(arrays, p.first, p.second) + " in a cell surface, the soup test does not");
    }
    for (const auto &p : soup) {
        for (std::uint32_t label : {arrays.cells[2 * p.first], arrays.cells[2 * p.first + 1]}) {
            if (manifold_labels.count(label) && both_in_cell(p.first, p.second, label) && !pmp_pairs.count(p)) {
                failures.add("the soup test finds " + pair_text(arrays, p.first, p.second) + " in cell " +
                             std::to_string(label) + ", PMP does not");
            }
        }
    }
    // (2) Every crossing pair of the library is an intersection for CGAL.
    std::size_t ours = lib.crossing_pairs.size() / 2;
    for (std::size_t i = 0; i < ours; ++i) {
        const std::pair<std::uint32_t, std::uint32_t> p(lib.crossing_pairs[2 * i], lib.crossing_pairs[2 * i + 1]);
        if (!soup_set.count(p)) failures.add("the library's crossing " + pair_text(arrays, p.first, p.second) + " does not intersect for CGAL");
    }
    // (3) No crossing for the library exactly when CGAL finds no self-intersection.
    if ((ours == 0) != soup.empty()) {
        std::size_t shown = 0;
        for (const auto &p : soup) {
            if (shown++ < 10) failures.add("CGAL self-intersection the library does not report: " + pair_text(arrays, p.first, p.second));
        }
        failures.add("the library reports " + std::to_string(ours) + " crossing pairs, CGAL " +
                     std::to_string(soup.size()) + " intersecting pairs");
    }
    std::size_t only_cgal = 0;
    std::map<int, std::size_t> by_shared;
    std::set<std::pair<std::uint32_t, std::uint32_t>> lib_set;
    for (std::size_t i = 0; i < ours; ++i) lib_set.emplace(lib.crossing_pairs[2 * i], lib.crossing_pairs[2 * i + 1]);
    for (const auto &p : soup) {
        if (!lib_set.count(p)) ++only_cgal, ++by_shared[shared_vertices(arrays, p.first, p.second)];
    }
    std::ostringstream summary;
    summary << cells.size() << " cells (" << manifold_cells << " closed 2-manifolds, " << rebuilt_cells
            << " pinched or open); worst relative hull volume difference " << worst_hull << ", volume "
            << worst_volume << "; self-intersecting pairs: per-cell PMP " << cell_pmp_pairs << ", whole mesh "
            << soup.size() << " (CGAL), crossing pairs " << ours << " (library)";
    if (only_cgal) {
        summary << "; CGAL-only pairs " << only_cgal << " (";
        for (const auto &[n, k] : by_shared) summary << k << " with " << n << " shared vertices ";
        summary << ")";
    }
    return failures.finish(summary.str());
}

std::vector<std::array<double, 3>> region_points(const MeshArrays &arrays, const std::vector<CellSurface> &cells) {
    std::vector<std::array<double, 3>> out;
    std::vector<std::uint32_t> missing;
    for (const CellSurface &cell : cells) {
        SM sm;
        if (!cell_mesh(arrays, cell, sm)) {
            missing.push_back(cell.label);
            out.push_back({NAN, NAN, NAN});
            continue;
        }
        CGAL::Side_of_triangle_mesh<SM, K> side(sm);
        // Candidates: just inside the largest triangles, along their inward normals.
        std::vector<std::pair<double, std::size_t>> by_area;
        for (std::size_t k = 0; k < cell.outward.size(); ++k) {
            const auto &t = cell.outward[k];
            by_area.emplace_back(-std::sqrt(CGAL::squared_area(point(arrays, t[0]), point(arrays, t[1]), point(arrays, t[2]))), k);
        }
        std::sort(by_area.begin(), by_area.end());
        bool found = false;
        std::array<double, 3> best{};
        for (std::size_t n = 0; n < std::min<std::size_t>(by_area.size(), 12) && !found; ++n) {
            const auto &t = cell.outward[by_area[n].second];
            const P p = point(arrays, t[0]), q = point(arrays, t[1]), r = point(arrays, t[2]);
            const K::Vector_3 normal = CGAL::cross_product(q - p, r - p);
            const double twice_area = std::sqrt(normal.squared_length());
            const double perimeter = std::sqrt(CGAL::squared_distance(p, q)) + std::sqrt(CGAL::squared_distance(q, r)) +
                                     std::sqrt(CGAL::squared_distance(r, p));
            const double inradius = twice_area / perimeter;
            const P centre = CGAL::centroid(p, q, r);
            for (double s : {0.5, 0.2, 0.05, 0.01}) {
                const P x = centre - normal * (inradius * s / twice_area);
                if (side(x) == CGAL::ON_BOUNDED_SIDE) {
                    best = {x.x(), x.y(), x.z()};
                    found = true;
                    break;
                }
            }
        }
        if (!found) missing.push_back(cell.label);
        out.push_back(found ? best : std::array<double, 3>{NAN, NAN, NAN});
    }
    if (!missing.empty()) {
        std::ostringstream s;
        s << "no point strictly inside " << missing.size() << " cells:";
        for (std::size_t i = 0; i < missing.size() && i < 30; ++i) s << " " << missing[i];
        fail(s.str());
    }
    return out;
}

}  // namespace harness
