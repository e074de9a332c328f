// Reference 3D Delaunay tetrahedrization with CGAL, for the cross-check of
// dracostem::geometry::delaunay (ctest, see CMakeLists.txt in this directory).
//
//   cgal_delaunay IN.xyz OUT.tets
//
// IN: "x y z" per line (empty lines and '#' comments skipped). OUT: one finite cell per
// line, its four 0-based point indices (input order) sorted ascending, lines sorted; the
// same format as `examples/delaunay_xyz.rs tetra`. Duplicate points are merged by CGAL
// into the first inserted one; we insert in input order through CGAL's spatial sort
// (insert(range) with info), which keeps the vertex of the first occurrence.
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_3<unsigned, Kernel>;
using Tds = CGAL::Triangulation_data_structure_3<Vb>;
using Delaunay = CGAL::Delaunay_triangulation_3<Kernel, Tds>;
using Point = Kernel::Point_3;

static bool read_points(const char* path, std::vector<std::pair<Point, unsigned>>& points) {
    std::ifstream in(path);
    if (!in) {
        std::cerr << "cgal_delaunay: cannot open " << path << "\n";
        return false;
    }
    std::string line;
    unsigned index = 0;
    while (std::getline(in, line)) {
        const auto first = line.find_first_not_of(" \t\r");
        if (first == std::string::npos || line[first] == '#') continue;
        std::istringstream fields(line);
        double x = 0.0, y = 0.0, z = 0.0;
        if (!(fields >> x >> y >> z)) {
            std::cerr << "cgal_delaunay: bad line " << (index + 1) << " in " << path << "\n";
            return false;
        }
        points.emplace_back(Point(x, y, z), index++);
    }
    return true;
}

int main(int argc, char** argv) {
    if (argc != 3) {
        std::cerr << "usage: cgal_delaunay IN.xyz OUT.tets\n";
        return 2;
    }
    std::vector<std::pair<Point, unsigned>> points;
    if (!read_points(argv[1], points)) return 1;

    // Insert one by one in input order so that, for duplicates, the vertex (and its index)
    // of the first occurrence is kept; the perturbed Delaunay triangulation itself does not
    // depend on the order.
    Delaunay dt;
    Delaunay::Vertex_handle hint;
    for (const auto& [p, index] : points) {
        const std::size_t before = dt.number_of_vertices();
        const Delaunay::Vertex_handle v = dt.insert(p, hint);
        if (dt.number_of_vertices() != before) v->info() = index;
        hint = v;
    }
    if (!dt.is_valid()) {
        std::cerr << "cgal_delaunay: invalid triangulation\n";
        return 1;
    }

    std::vector<std::array<unsigned, 4>> cells;
    cells.reserve(dt.number_of_finite_cells());
    if (dt.dimension() == 3) {
        for (const auto c : dt.finite_cell_handles()) {
            std::array<unsigned, 4> t{};
            for (int i = 0; i < 4; ++i) t[static_cast<std::size_t>(i)] = c->vertex(i)->info();
            std::sort(t.begin(), t.end());
            cells.push_back(t);
        }
    }
    std::sort(cells.begin(), cells.end());

    std::ofstream out(argv[2]);
    if (!out) {
        std::cerr << "cgal_delaunay: cannot write " << argv[2] << "\n";
        return 1;
    }
    for (const auto& t : cells) out << t[0] << ' ' << t[1] << ' ' << t[2] << ' ' << t[3] << '\n';
    return out ? 0 : 1;
}
