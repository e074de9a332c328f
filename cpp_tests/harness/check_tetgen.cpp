// FEM-readiness with TetGen: the wall mesh written as a piecewise linear complex (.smesh,
// every triangle a facet, one region point strictly inside each cell with the cell label as
// region number) must pass TetGen's self-intersection check (-d) and tetrahedralize with
// quality refinement (-pYq1.4A) into a mesh that keeps every wall triangle as a face, has
// exactly one region per cell, and whose regions' tetrahedra add up to the library's cell
// volumes within 1e-6 (relative). -Y (no Steiner point on the walls) makes the tetrahedra
// conform to our walls exactly; without it TetGen's facet recovery merges nearly coplanar
// wall triangles and re-triangulates them, which moved cell volumes by up to 2e-5 on the
// generated tissue's DRACO mesh (and -q1.4 then took minutes). The tetgen executable runs
// out of process (it is AGPL, and a crash is then a failed check, not a crashed harness).
#include "checks.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include <sys/wait.h>

namespace harness {
namespace {

/// Runs `command` (stderr merged into stdout); returns its exit status and output.
int run(const std::string &command, std::string &output) {
    output.clear();
    FILE *pipe = popen((command + " 2>&1").c_str(), "r");
    if (!pipe) fail("cannot run " + command);
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) output.append(buf, n);
    const int status = pclose(pipe);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

std::string tail(const std::string &s, std::size_t lines) {
    std::size_t pos = s.size(), count = 0;
    while (pos > 0 && count <= lines) {
        pos = s.rfind('\n', pos - 1);
        if (pos == std::string::npos) return s;
        ++count;
    }
    return s.substr(pos + 1);
}

/// Reads the first non-comment line's numbers, then the next `rows` such lines.
std::vector<std::vector<double>> read_table(const std::string &path, std::vector<double> &header) {
    std::ifstream in(path);
    if (!in) fail("TetGen wrote no " + path);
    std::string line;
    std::vector<std::vector<double>> rows;
    bool have_header = false;
    std::size_t expected = 0;
    while (std::getline(in, line)) {
        const std::size_t hash = line.find('#');
        if (hash != std::string::npos) line.resize(hash);
        std::istringstream fields(line);
        std::vector<double> v;
        double x;
        while (fields >> x) v.push_back(x);
        if (v.empty()) continue;
        if (!have_header) {
            header = v;
            have_header = true;
            expected = std::size_t(v[0]);
            rows.reserve(expected);
            continue;
        }
        rows.push_back(std::move(v));
        if (rows.size() == expected) break;
    }
    if (!have_header || rows.size() != expected) fail(path + " is truncated");
    return rows;
}

/// The wall triangles and cells behind TetGen's "(a, b, c) and (d, e, f)" lines of -d.
std::string name_intersections(const MeshArrays &arrays, const std::string &output) {
    std::map<std::array<long, 3>, std::size_t> triangle_of;
    for (std::size_t t = 0; t < arrays.triangle_count(); ++t) {
        std::array<long, 3> key{long(arrays.tri[3 * t]), long(arrays.tri[3 * t + 1]), long(arrays.tri[3 * t + 2])};
        std::sort(key.begin(), key.end());
        triangle_of[key] = t;
    }
    std::set<std::uint32_t> cells;
    std::size_t pairs = 0, unknown = 0;
    std::istringstream lines(output);
    std::string line;
    while (std::getline(lines, line)) {
        long v[6];
        if (std::sscanf(line.c_str(), " (%ld, %ld, %ld) and (%ld, %ld, %ld)", &v[0], &v[1], &v[2], &v[3], &v[4],
                        &v[5]) != 6) {
            continue;
        }
        ++pairs;
        for (int k = 0; k < 2; ++k) {
            std::array<long, 3> key{v[3 * k], v[3 * k + 1], v[3 * k + 2]};
            std::sort(key.begin(), key.end());
            auto it = triangle_of.find(key);
            if (it == triangle_of.end()) {
                ++unknown;
                continue;
            }
            for (int side = 0; side < 2; ++side) {
                const std::uint32_t c = arrays.cells[2 * it->second + std::size_t(side)];
                if (c != arrays.exterior) cells.insert(c);
            }
        }
    }
    std::ostringstream s;
    s << pairs << " intersecting triangle pairs listed by tetgen -d";
    if (unknown) s << " (" << unknown << " triangles not found in the mesh)";
    s << "; the cells of their walls (" << cells.size() << "):";
    std::size_t shown = 0;
    for (std::uint32_t c : cells) {
        if (shown++ == 60) {
            s << " ...";
            break;
        }
        s << " " << c;
    }
    return s.str();
}

}  // namespace

int check_fem(const std::string &dump, const std::string &prefix, const std::string &tetgen,
              const std::string &switches) {
    const MeshArrays arrays = read_dump(dump);
    Options options = make_options();
    Mesh mesh = mesh_from(arrays, options.get());
    const LibraryMeasures lib = library_measures(mesh.get());
    const std::vector<CellSurface> cells = cell_surfaces(arrays);
    Failures failures("fem " + dump);
    Stopwatch clock;
    const std::vector<std::array<double, 3>> regions = region_points(arrays, cells);
    // The PLC.
    {
        std::ofstream out(prefix + ".smesh", std::ios::trunc);
        out << "# dracostem wall mesh " << dump << ": " << arrays.vertex_count() << " vertices, "
            << arrays.triangle_count() << " triangles, " << cells.size() << " cells (region number = label)\n";
        out << arrays.vertex_count() << " 3 0 0\n";
        for (std::size_t v = 0; v < arrays.vertex_count(); ++v) {
            out << v << " " << exact(arrays.xyz[3 * v]) << " " << exact(arrays.xyz[3 * v + 1]) << " "
                << exact(arrays.xyz[3 * v + 2]) << "\n";
        }
        out << arrays.triangle_count() << " 0\n";
        for (std::size_t t = 0; t < arrays.triangle_count(); ++t) {
            out << "3 " << arrays.tri[3 * t] << " " << arrays.tri[3 * t + 1] << " " << arrays.tri[3 * t + 2] << "\n";
        }
        out << "0\n" << cells.size() << "\n";
        for (std::size_t c = 0; c < cells.size(); ++c) {
            out << c + 1 << " " << exact(regions[c][0]) << " " << exact(regions[c][1]) << " " << exact(regions[c][2])
                << " " << cells[c].label << " -1\n";
        }
        if (!out) fail("writing " + prefix + ".smesh failed");
    }
    const double plc_seconds = clock.seconds();
    // Self-intersection check.
    std::string output;
    Stopwatch d_clock;
    int rc = run("\"" + tetgen + "\" -d \"" + prefix + ".smesh\"", output);
    const double d_seconds = d_clock.seconds();
    const bool no_intersection = output.find("No faces are intersecting") != std::string::npos;
    if (rc != 0 || !no_intersection) {
        failures.add("tetgen -d (exit " + std::to_string(rc) + ") does not report \"No faces are intersecting\":\n" +
                     tail(output, 12));
        failures.add(name_intersections(arrays, output));
        return failures.finish("the PLC is not free of self-intersections");
    }
    // Tetrahedralization with region attributes.
    Stopwatch mesh_clock;
    rc = run("\"" + tetgen + "\" -" + switches + "Q \"" + prefix + ".smesh\"", output);
    const double mesh_seconds = mesh_clock.seconds();
    if (rc != 0) {
        failures.add("tetgen -" + switches + " failed (exit " + std::to_string(rc) + "):\n" + tail(output, 25));
        return failures.finish("no tetrahedral mesh");
    }
    std::vector<double> node_header, ele_header;
    const auto nodes = read_table(prefix + ".1.node", node_header);
    const auto tets = read_table(prefix + ".1.ele", ele_header);
    if (nodes.empty() || tets.empty() || ele_header.size() < 3 || ele_header[2] < 1) {
        failures.add("TetGen's mesh has no tetrahedra or no region attribute");
        return failures.finish("no usable tetrahedral mesh");
    }
    // Every wall triangle is a face of the tetrahedral mesh (the walls are conforming).
    {
        std::vector<double> face_header;
        const auto faces = read_table(prefix + ".1.face", face_header);
        const long first_face_node = long(nodes.front()[0]);
        std::set<std::array<long, 3>> tetgen_faces;
        for (const auto &f : faces) {
            std::array<long, 3> key{long(f[1]) - first_face_node, long(f[2]) - first_face_node,
                                    long(f[3]) - first_face_node};
            std::sort(key.begin(), key.end());
            tetgen_faces.insert(key);
        }
        std::size_t lost = 0;
        for (std::size_t t = 0; t < arrays.triangle_count(); ++t) {
            std::array<long, 3> key{long(arrays.tri[3 * t]), long(arrays.tri[3 * t + 1]), long(arrays.tri[3 * t + 2])};
            std::sort(key.begin(), key.end());
            if (!tetgen_faces.count(key) && lost++ < 10) {
                failures.add("wall triangle " + std::to_string(t) + " [" + std::to_string(arrays.cells[2 * t]) + "|" +
                             std::to_string(arrays.cells[2 * t + 1]) + "] is not a face of TetGen's mesh");
            }
        }
        if (lost) failures.add(std::to_string(lost) + " wall triangles are not faces of TetGen's mesh");
    }
    const long first = long(nodes.front()[0]);
    std::map<long, double> region_volume;
    std::map<long, std::size_t> region_tets;
    for (const auto &t : tets) {
        std::array<const std::vector<double> *, 4> p{};
        for (int k = 0; k < 4; ++k) p[std::size_t(k)] = &nodes.at(std::size_t(long(t[std::size_t(k) + 1]) - first));
        auto d = [&](int k, int a) { return (*p[std::size_t(k)])[std::size_t(a) + 1] - (*p[0])[std::size_t(a) + 1]; };
        const double det = d(1, 0) * (d(2, 1) * d(3, 2) - d(2, 2) * d(3, 1)) -
                           d(1, 1) * (d(2, 0) * d(3, 2) - d(2, 2) * d(3, 0)) +
                           d(1, 2) * (d(2, 0) * d(3, 1) - d(2, 1) * d(3, 0));
        const long attribute = long(std::lround(t[5]));
        region_volume[attribute] += std::fabs(det) / 6.0;
        ++region_tets[attribute];
    }
    double worst = 0;
    for (std::size_t c = 0; c < lib.cell_labels.size(); ++c) {
        const long label = long(lib.cell_labels[c]);
        auto it = region_volume.find(label);
        if (it == region_volume.end()) {
            failures.add("cell " + std::to_string(label) + ": no tetrahedron carries its region number");
            continue;
        }
        const double err = std::fabs(it->second - lib.cell_volumes[c]) / std::fabs(lib.cell_volumes[c]);
        worst = std::max(worst, err);
        if (!(err <= 1e-6)) {
            failures.add("cell " + std::to_string(label) + ": its " + std::to_string(region_tets[label]) +
                         " tetrahedra hold " + exact(it->second) + " um3, the library's cell volume is " +
                         exact(lib.cell_volumes[c]) + " (relative difference " + exact(err) + ")");
        }
    }
    for (const auto &[attribute, volume] : region_volume) {
        if (lib.cell_index(std::uint32_t(attribute)) < 0 || attribute <= 0) {
            failures.add("region " + std::to_string(attribute) + " (" + std::to_string(region_tets[attribute]) +
                         " tetrahedra, " + exact(volume) + " um3) is not a cell");
        }
    }
    std::ostringstream summary;
    summary << arrays.triangle_count() << " facets, " << cells.size() << " region points (" << plc_seconds
            << " s); tetgen -d: no intersecting faces (" << d_seconds << " s); tetgen -" << switches << ": every wall triangle a face, " << nodes.size()
            << " nodes, " << tets.size() << " tetrahedra in " << region_volume.size() << " regions (" << mesh_seconds
            << " s); worst relative region volume difference " << worst;
    return failures.finish(summary.str());
}

}  // namespace harness
