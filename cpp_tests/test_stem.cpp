// C++17 test of STEM through the C API, as a C++ FEM code would drive it: external
// meshes given from arrays and read from a PLY file are enhanced (with and without the
// image), the result is embedded (no crossing triangle pairs) and keeps every cell; an
// invalid external mesh is refused with a message, and a cancelled enhancement leaves the
// mesh as it was.
#include "dracostem.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

struct OptionsDeleter {
    void operator()(dracostem_options *o) const { dracostem_options_free(o); }
};
struct ImageDeleter {
    void operator()(dracostem_image *i) const { dracostem_image_free(i); }
};
struct TissueDeleter {
    void operator()(dracostem_tissue *t) const { dracostem_tissue_free(t); }
};
struct MeshDeleter {
    void operator()(dracostem_mesh *m) const { dracostem_mesh_free(m); }
};
struct QualityDeleter {
    void operator()(dracostem_quality *q) const { dracostem_quality_free(q); }
};
using Options = std::unique_ptr<dracostem_options, OptionsDeleter>;
using Image = std::unique_ptr<dracostem_image, ImageDeleter>;
using Tissue = std::unique_ptr<dracostem_tissue, TissueDeleter>;
using Mesh = std::unique_ptr<dracostem_mesh, MeshDeleter>;
using Quality = std::unique_ptr<dracostem_quality, QualityDeleter>;

int failures = 0;

void check(bool ok, const char *what, int line) {
    if (!ok) {
        std::fprintf(stderr, "test_stem.cpp:%d: CHECK failed: %s\n", line, what);
        ++failures;
    }
}
#define CHECK(cond) check((cond), #cond, __LINE__)

void require(dracostem_status status, const char *what, const char *message) {
    if (status != DRACOSTEM_STATUS_OK) {
        throw std::runtime_error(std::string(what) + ": " + dracostem_status_str(status) + ": " + message);
    }
}

Options make_options(const std::vector<std::pair<const char *, const char *>> &pairs) {
    dracostem_options *raw = nullptr;
    require(dracostem_options_new(&raw), "dracostem_options_new", "");
    Options options(raw);
    for (const auto &kv : pairs) {
        require(dracostem_options_set(raw, kv.first, kv.second), kv.first, dracostem_options_last_error(raw));
    }
    return options;
}

/// A generated tissue: a ball of radius 13 voxels cut into the Voronoi cells of 24
/// pseudo-random seeds (labels 2..25, background 1), voxels of 0.5 µm.
std::vector<std::uint16_t> voronoi_ball(std::size_t n) {
    std::uint64_t state = 12345;
    auto next = [&state]() {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) / double(1ull << 53);
    };
    const double c = 0.5 * double(n - 1), radius = 13.0;
    std::vector<double> seeds;
    while (seeds.size() < 3 * 24) {
        double p[3] = {c + radius * (2 * next() - 1), c + radius * (2 * next() - 1), c + radius * (2 * next() - 1)};
        double r2 = 0;
        for (double x : p) r2 += (x - c) * (x - c);
        if (r2 < 0.8 * radius * radius) seeds.insert(seeds.end(), p, p + 3);
    }
    std::vector<std::uint16_t> labels(n * n * n, 1);
    for (std::size_t k = 0; k < n; ++k)
        for (std::size_t j = 0; j < n; ++j)
            for (std::size_t i = 0; i < n; ++i) {
                double p[3] = {double(i), double(j), double(k)};
                double r2 = 0;
                for (double x : p) r2 += (x - c) * (x - c);
                if (r2 > radius * radius) continue;
                std::size_t best = 0;
                double best_d = 1e300;
                for (std::size_t s = 0; s < seeds.size() / 3; ++s) {
                    double d = 0;
                    for (int a = 0; a < 3; ++a) d += (p[a] - seeds[3 * s + a]) * (p[a] - seeds[3 * s + a]);
                    if (d < best_d) best_d = d, best = s;
                }
                labels[i + n * (j + n * k)] = std::uint16_t(2 + best);
            }
    return labels;
}

struct Arrays {
    std::vector<double> xyz;
    std::vector<std::uint32_t> triangles, cells;
};

Arrays arrays_of(const dracostem_mesh *mesh) {
    const double *xyz = nullptr;
    const std::uint32_t *ijk = nullptr, *pairs = nullptr;
    std::size_t nv = 0, nt = 0, np = 0;
    require(dracostem_mesh_vertices(mesh, &xyz, &nv), "vertices", "");
    require(dracostem_mesh_triangles(mesh, &ijk, &nt), "triangles", "");
    require(dracostem_mesh_triangle_cells(mesh, &pairs, &np), "triangle cells", "");
    return Arrays{std::vector<double>(xyz, xyz + 3 * nv), std::vector<std::uint32_t>(ijk, ijk + 3 * nt),
                  std::vector<std::uint32_t>(pairs, pairs + 2 * np)};
}

Mesh mesh_from(const Arrays &a, const dracostem_options *options) {
    dracostem_mesh *raw = nullptr;
    require(dracostem_mesh_from_arrays(a.xyz.data(), a.xyz.size() / 3, a.triangles.data(), a.cells.data(),
                                       a.cells.size() / 2, 1, options, &raw),
            "dracostem_mesh_from_arrays", dracostem_options_last_error(options));
    return Mesh(raw);
}

dracostem_mesh_summary summary(const dracostem_mesh *mesh) {
    dracostem_mesh_summary s{};
    require(dracostem_mesh_info(mesh, &s), "dracostem_mesh_info", "");
    return s;
}

std::size_t crossings(const dracostem_mesh *mesh) {
    const std::uint32_t *pairs = nullptr;
    std::size_t count = 0;
    require(dracostem_mesh_crossing_pairs(mesh, &pairs, &count), "crossing pairs", "");
    return count;
}

dracostem_quality_summary quality(const dracostem_mesh *mesh, const dracostem_tissue *tissue,
                                  const dracostem_options *options) {
    dracostem_quality *raw = nullptr;
    require(dracostem_quality_compute(mesh, nullptr, tissue, options, &raw), "quality",
            dracostem_options_last_error(options));
    Quality q(raw);
    dracostem_quality_summary s{};
    require(dracostem_quality_info(q.get(), &s), "quality info", "");
    return s;
}

int32_t cancel_at_optimize(const char *step, double, void *userdata) {
    ++*static_cast<int *>(userdata);
    return std::strcmp(step, "stem optimize") == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char **argv) {
    const std::string dir = argc > 1 ? argv[1] : ".";
    Options options = make_options({{"method", "draco"}});
    const std::size_t n = 32;
    std::vector<std::uint16_t> labels = voronoi_ball(n);
    dracostem_image *raw_image = nullptr;
    require(dracostem_image_from_buffer(labels.data(), DRACOSTEM_SAMPLE_TYPE_U16, n, n, n, 0.5, 0.5, 0.5,
                                        options.get(), &raw_image),
            "image", dracostem_options_last_error(options.get()));
    Image image(raw_image);
    dracostem_tissue *raw_tissue = nullptr;
    require(dracostem_tissue_new(image.get(), options.get(), nullptr, nullptr, &raw_tissue), "tissue",
            dracostem_options_last_error(options.get()));
    Tissue tissue(raw_tissue);
    dracostem_mesh *raw_draco = nullptr;
    require(dracostem_tissue_mesh(tissue.get(), options.get(), nullptr, nullptr, &raw_draco), "DRACO",
            dracostem_options_last_error(options.get()));
    Mesh draco(raw_draco);
    const dracostem_mesh_summary before = summary(draco.get());
    const dracostem_quality_summary q_before = quality(draco.get(), tissue.get(), options.get());

    // 1. An external mesh from arrays (here DRACO's, copied out), enhanced against the image.
    Arrays a = arrays_of(draco.get());
    Mesh external = mesh_from(a, options.get());
    require(dracostem_mesh_enhance(external.get(), tissue.get(), options.get(), nullptr, nullptr), "enhance",
            dracostem_mesh_last_error(external.get()));
    const dracostem_mesh_summary after = summary(external.get());
    CHECK(after.cell_count == before.cell_count);
    CHECK(after.triangle_count > 2 * before.triangle_count);
    CHECK(crossings(external.get()) == 0);
    CHECK(dracostem_mesh_check(external.get()) == DRACOSTEM_STATUS_OK);
    dracostem_stem_report report{};
    CHECK(dracostem_mesh_stem_report(external.get(), &report) == DRACOSTEM_STATUS_OK);
    CHECK(report.triangles == after.triangle_count);
    CHECK(report.cells == after.cell_count);
    CHECK(report.crossing_triangle_pairs == 0);
    CHECK(report.remesh_splits + report.remesh_collapses > 0);
    CHECK(report.attach_samples > 0);
    CHECK(report.optimize_passes > 0);
    CHECK(report.edge_length > 0.0);
    const dracostem_quality_summary q_after = quality(external.get(), tissue.get(), options.get());
    std::printf("DRACO-Star mean %.3f min %.3f -> DRACO-STEM mean %.3f min %.3f (%llu -> %llu triangles)\n",
                q_before.mean, q_before.min, q_after.mean, q_after.min, (unsigned long long)before.triangle_count,
                (unsigned long long)after.triangle_count);
    CHECK(q_after.mean > q_before.mean);
    CHECK(q_after.min > q_before.min);

    // 2. The same mesh written to PLY, read back, enhanced without an image.
    const std::string ply = dir + "/test_stem_draco.ply";
    require(dracostem_mesh_write(draco.get(), ply.c_str(), DRACOSTEM_MESH_FORMAT_PLY), "write",
            dracostem_mesh_last_error(draco.get()));
    dracostem_mesh *raw_read = nullptr;
    require(dracostem_mesh_read(ply.c_str(), options.get(), &raw_read), "dracostem_mesh_read",
            dracostem_options_last_error(options.get()));
    Mesh read(raw_read);
    CHECK(summary(read.get()).triangle_count == before.triangle_count);
    require(dracostem_mesh_enhance(read.get(), nullptr, options.get(), nullptr, nullptr), "enhance (no image)",
            dracostem_mesh_last_error(read.get()));
    CHECK(summary(read.get()).cell_count == before.cell_count);
    CHECK(crossings(read.get()) == 0);
    CHECK(dracostem_mesh_stem_report(read.get(), &report) == DRACOSTEM_STATUS_OK);
    CHECK(report.attach_samples == 0);

    // 3. Not a tissue complex (one triangle missing: an open cell): refused, with where.
    Arrays open = a;
    open.triangles.resize(open.triangles.size() - 3);
    open.cells.resize(open.cells.size() - 2);
    Mesh broken = mesh_from(open, options.get());
    CHECK(dracostem_mesh_enhance(broken.get(), tissue.get(), options.get(), nullptr, nullptr) ==
          DRACOSTEM_STATUS_INVALID_ARGUMENT);
    const std::string message = dracostem_mesh_last_error(broken.get());
    std::printf("open mesh refused: %s\n", message.c_str());
    CHECK(message.find("cell") != std::string::npos);
    CHECK(summary(broken.get()).triangle_count == open.cells.size() / 2);

    // 4. Cancelled during the optimization: the mesh is as it was.
    Mesh again = mesh_from(a, options.get());
    int calls = 0;
    CHECK(dracostem_mesh_enhance(again.get(), tissue.get(), options.get(), cancel_at_optimize, &calls) ==
          DRACOSTEM_STATUS_CANCELLED);
    CHECK(calls > 1);
    Arrays unchanged = arrays_of(again.get());
    CHECK(unchanged.xyz == a.xyz);
    CHECK(unchanged.triangles == a.triangles);
    CHECK(dracostem_mesh_stem_report(again.get(), &report) == DRACOSTEM_STATUS_NOT_AVAILABLE);

    // 5. A wrong option value is refused before any work.
    Options bad = make_options({});
    CHECK(dracostem_options_set(bad.get(), "stem_weight_image", "-1") == DRACOSTEM_STATUS_INVALID_ARGUMENT);

    if (failures) return 1;
    std::printf("stem_cpp: all checks passed\n");
    return 0;
}
