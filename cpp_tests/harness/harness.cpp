// Common pieces of the comparison harness: see harness.hpp.
#include "harness.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

namespace harness {

void fail(const std::string &message) { throw Error(message); }

void check(dracostem_status status, const std::string &what, const char *last_error) {
    if (status != DRACOSTEM_STATUS_OK) {
        fail(what + ": " + dracostem_status_str(status) + ": " + (last_error ? last_error : ""));
    }
}

Options make_options(const std::vector<std::pair<std::string, std::string>> &settings) {
    dracostem_options *raw = nullptr;
    check(dracostem_options_new(&raw), "dracostem_options_new", "");
    Options options(raw);
    for (const auto &[key, value] : settings) {
        check(dracostem_options_set(raw, key.c_str(), value.c_str()), "option " + key + "=" + value,
              dracostem_options_last_error(raw));
    }
    return options;
}

Image load_image(const std::string &path, const dracostem_options *options) {
    dracostem_image *raw = nullptr;
    check(dracostem_image_load(path.c_str(), options, &raw), "loading " + path + " (set DRACOSTEM_DATA)",
          dracostem_options_last_error(options));
    return Image(raw);
}

Tissue make_tissue(const dracostem_image *image, const dracostem_options *options) {
    dracostem_tissue *raw = nullptr;
    check(dracostem_tissue_new(image, options, nullptr, nullptr, &raw), "dracostem_tissue_new",
          dracostem_options_last_error(options));
    return Tissue(raw);
}

dracostem_image_summary image_info(const dracostem_image *image) {
    dracostem_image_summary info{};
    check(dracostem_image_info(image, &info), "dracostem_image_info", dracostem_image_last_error(image));
    return info;
}

template <typename T>
static std::vector<T> copy_view(const T *data, std::size_t n) {
    if (n == 0) return {};
    if (data == nullptr) fail("a library view of " + std::to_string(n) + " elements is NULL");
    return std::vector<T>(data, data + n);
}

MeshArrays arrays_of(const dracostem_mesh *mesh) {
    MeshArrays a;
    dracostem_mesh_summary info{};
    check(dracostem_mesh_info(mesh, &info), "dracostem_mesh_info", dracostem_mesh_last_error(mesh));
    a.exterior = info.exterior;
    const double *xyz = nullptr;
    const std::uint32_t *tri = nullptr, *cells = nullptr;
    std::size_t nv = 0, nt = 0, nc = 0;
    check(dracostem_mesh_vertices(mesh, &xyz, &nv), "dracostem_mesh_vertices", dracostem_mesh_last_error(mesh));
    check(dracostem_mesh_triangles(mesh, &tri, &nt), "dracostem_mesh_triangles", dracostem_mesh_last_error(mesh));
    check(dracostem_mesh_triangle_cells(mesh, &cells, &nc), "dracostem_mesh_triangle_cells",
          dracostem_mesh_last_error(mesh));
    if (nc != nt) fail("triangle_cells count differs from the triangle count");
    a.xyz = copy_view(xyz, 3 * nv);
    a.tri = copy_view(tri, 3 * nt);
    a.cells = copy_view(cells, 2 * nt);
    return a;
}

Mesh mesh_from(const MeshArrays &a, const dracostem_options *options) {
    dracostem_mesh *raw = nullptr;
    check(dracostem_mesh_from_arrays(a.xyz.data(), a.vertex_count(), a.tri.data(), a.cells.data(),
                                     a.triangle_count(), a.exterior, options, &raw),
          "dracostem_mesh_from_arrays", options ? dracostem_options_last_error(options) : "");
    return Mesh(raw);
}

static const char kDumpMagic[8] = {'D', 'S', 'M', 'E', 'S', 'H', '1', '\n'};

void write_dump(const MeshArrays &a, const std::string &path) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) fail("cannot write " + path);
    std::uint64_t nv = a.vertex_count(), nt = a.triangle_count();
    std::uint32_t ext = a.exterior;
    out.write(kDumpMagic, sizeof kDumpMagic);
    out.write(reinterpret_cast<const char *>(&nv), sizeof nv);
    out.write(reinterpret_cast<const char *>(&nt), sizeof nt);
    out.write(reinterpret_cast<const char *>(&ext), sizeof ext);
    out.write(reinterpret_cast<const char *>(a.xyz.data()), std::streamsize(a.xyz.size() * sizeof(double)));
    out.write(reinterpret_cast<const char *>(a.tri.data()), std::streamsize(a.tri.size() * 4));
    out.write(reinterpret_cast<const char *>(a.cells.data()), std::streamsize(a.cells.size() * 4));
    if (!out) fail("writing " + path + " failed");
}

MeshArrays read_dump(const std::string &path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail("cannot read " + path + " (made by the comparison run: see its ctest fixture)");
    char magic[8];
    std::uint64_t nv = 0, nt = 0;
    MeshArrays a;
    in.read(magic, sizeof magic);
    in.read(reinterpret_cast<char *>(&nv), sizeof nv);
    in.read(reinterpret_cast<char *>(&nt), sizeof nt);
    in.read(reinterpret_cast<char *>(&a.exterior), sizeof a.exterior);
    if (!in || std::memcmp(magic, kDumpMagic, sizeof magic) != 0 || nv > (1ull << 32) || nt > (1ull << 32)) {
        fail(path + " is not a mesh dump");
    }
    a.xyz.resize(3 * nv);
    a.tri.resize(3 * nt);
    a.cells.resize(2 * nt);
    in.read(reinterpret_cast<char *>(a.xyz.data()), std::streamsize(a.xyz.size() * sizeof(double)));
    in.read(reinterpret_cast<char *>(a.tri.data()), std::streamsize(a.tri.size() * 4));
    in.read(reinterpret_cast<char *>(a.cells.data()), std::streamsize(a.cells.size() * 4));
    if (!in) fail(path + " is truncated");
    return a;
}

std::vector<CellSurface> cell_surfaces(const MeshArrays &a) {
    std::map<std::uint32_t, CellSurface> by_label;
    for (std::size_t t = 0; t < a.triangle_count(); ++t) {
        for (int side = 0; side < 2; ++side) {
            const std::uint32_t label = a.cells[2 * t + side];
            if (label == a.exterior) continue;
            CellSurface &s = by_label[label];
            s.label = label;
            s.triangles.push_back(std::uint32_t(t));
            std::array<std::uint32_t, 3> tri{a.tri[3 * t], a.tri[3 * t + 1], a.tri[3 * t + 2]};
            if (side == 1) std::swap(tri[1], tri[2]);
            s.outward.push_back(tri);
        }
    }
    std::vector<CellSurface> out;
    out.reserve(by_label.size());
    for (auto &[label, s] : by_label) {
        for (const auto &tri : s.outward) s.vertices.insert(s.vertices.end(), tri.begin(), tri.end());
        std::sort(s.vertices.begin(), s.vertices.end());
        s.vertices.erase(std::unique(s.vertices.begin(), s.vertices.end()), s.vertices.end());
        out.push_back(std::move(s));
    }
    return out;
}

long LibraryMeasures::cell_index(std::uint32_t label) const {
    auto it = std::lower_bound(cell_labels.begin(), cell_labels.end(), label);
    return it != cell_labels.end() && *it == label ? long(it - cell_labels.begin()) : -1;
}

long LibraryMeasures::edge_index(std::uint32_t a, std::uint32_t b) const {
    if (a > b) std::swap(a, b);
    std::size_t lo = 0, hi = edges.size() / 2;
    while (lo < hi) {
        std::size_t mid = (lo + hi) / 2;
        const std::uint32_t ea = edges[2 * mid], eb = edges[2 * mid + 1];
        if (ea < a || (ea == a && eb < b)) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    return lo < edges.size() / 2 && edges[2 * lo] == a && edges[2 * lo + 1] == b ? long(lo) : -1;
}

LibraryMeasures library_measures(const dracostem_mesh *mesh) {
    LibraryMeasures m;
    const char *e = nullptr;
    auto err = [&] { return e = dracostem_mesh_last_error(mesh); };
    const std::uint32_t *labels = nullptr;
    std::size_t n = 0;
    check(dracostem_mesh_cell_labels(mesh, &labels, &n), "dracostem_mesh_cell_labels", err());
    m.cell_labels = copy_view(labels, n);
    const double *volumes = nullptr, *areas = nullptr, *hull = nullptr;
    std::size_t nc = 0;
    check(dracostem_mesh_cell_geometry(mesh, &volumes, &areas, nullptr, nullptr, &nc), "dracostem_mesh_cell_geometry",
          err());
    if (nc != n) fail("cell_geometry count differs from cell_labels");
    m.cell_volumes = copy_view(volumes, nc);
    m.cell_areas = copy_view(areas, nc);
    const std::uint32_t *open = nullptr, *pe = nullptr, *pv = nullptr;
    check(dracostem_mesh_cell_measures(mesh, &hull, &open, &pe, &pv, &nc), "dracostem_mesh_cell_measures", err());
    if (nc != n) fail("cell_measures count differs from cell_labels");
    m.hull_volumes = copy_view(hull, nc);
    m.open_edges = copy_view(open, nc);
    m.pinched_edges = copy_view(pe, nc);
    m.pinched_vertices = copy_view(pv, nc);
    const std::uint32_t *offsets = nullptr, *sv = nullptr, *sval = nullptr;
    check(dracostem_mesh_cell_surfaces(mesh, &offsets, &sv, &sval, &nc), "dracostem_mesh_cell_surfaces", err());
    if (nc != n) fail("cell_surfaces count differs from cell_labels");
    m.surface_offsets = copy_view(offsets, nc + 1);
    m.surface_vertices = copy_view(sv, m.surface_offsets.back());
    m.surface_valences = copy_view(sval, m.surface_offsets.back());
    const double *tareas = nullptr, *angles = nullptr;
    std::size_t nt = 0;
    check(dracostem_mesh_triangle_measures(mesh, &tareas, &angles, &nt), "dracostem_mesh_triangle_measures", err());
    m.triangle_areas = copy_view(tareas, nt);
    m.triangle_angles = copy_view(angles, 3 * nt);
    const std::uint32_t *edges = nullptr, *counts = nullptr;
    const double *lengths = nullptr;
    std::size_t ne = 0;
    check(dracostem_mesh_edge_measures(mesh, &edges, &lengths, &counts, &ne), "dracostem_mesh_edge_measures", err());
    m.edges = copy_view(edges, 2 * ne);
    m.edge_lengths = copy_view(lengths, ne);
    m.edge_triangle_counts = copy_view(counts, ne);
    const std::uint32_t *valences = nullptr;
    std::size_t nv = 0;
    check(dracostem_mesh_vertex_valences(mesh, &valences, &nv), "dracostem_mesh_vertex_valences", err());
    m.vertex_valences = copy_view(valences, nv);
    const std::uint32_t *pairs = nullptr;
    std::size_t np = 0;
    check(dracostem_mesh_crossing_pairs(mesh, &pairs, &np), "dracostem_mesh_crossing_pairs", err());
    m.crossing_pairs = copy_view(pairs, 2 * np);
    return m;
}

Closure closure_of(const dracostem_mesh *mesh) {
    const std::uint32_t *open = nullptr, *pe = nullptr, *pv = nullptr;
    std::size_t n = 0;
    check(dracostem_mesh_cell_measures(mesh, nullptr, &open, &pe, &pv, &n), "dracostem_mesh_cell_measures",
          dracostem_mesh_last_error(mesh));
    Closure c;
    c.cells = n;
    for (std::size_t i = 0; i < n; ++i) {
        c.open_cells += open[i] > 0;
        c.pinched_cells += (pe[i] + pv[i]) > 0;
        c.open_edges += open[i];
        c.pinched_edges += pe[i];
        c.pinched_vertices += pv[i];
    }
    return c;
}

bool close_rel(double a, double b, double tol, double floor) {
    const double scale = std::max({std::fabs(a), std::fabs(b), floor});
    return std::fabs(a - b) <= tol * scale;
}

void Failures::add(const std::string &message) {
    if (count_ < 40) std::cerr << check_ << ": " << message << "\n";
    if (count_ == 40) std::cerr << check_ << ": (further failures not printed)\n";
    ++count_;
}

int Failures::finish(const std::string &summary) const {
    if (count_ == 0) {
        std::cout << check_ << ": OK: " << summary << "\n";
        return 0;
    }
    std::cerr << check_ << ": FAILED (" << count_ << " disagreements): " << summary << "\n";
    return 1;
}

std::string exact(double x) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
}

}  // namespace harness
