// C++17 test of the dracostem C API through small RAII wrappers (unique_ptr deleters),
// as a C++ FEM code would use it.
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
struct MeshDeleter {
    void operator()(dracostem_mesh *m) const { dracostem_mesh_free(m); }
};
using Options = std::unique_ptr<dracostem_options, OptionsDeleter>;
using Image = std::unique_ptr<dracostem_image, ImageDeleter>;
using Mesh = std::unique_ptr<dracostem_mesh, MeshDeleter>;

int failures = 0;

void check(bool ok, const char *what, int line) {
    if (!ok) {
        std::fprintf(stderr, "test_capi.cpp:%d: CHECK failed: %s\n", line, what);
        ++failures;
    }
}
#define CHECK(cond) check((cond), #cond, __LINE__)

Options make_options() {
    dracostem_options *raw = nullptr;
    if (dracostem_options_new(&raw) != DRACOSTEM_STATUS_OK) throw std::runtime_error("options");
    return Options(raw);
}

Image image_from(const std::vector<std::uint32_t> &labels, std::size_t nx, std::size_t ny, std::size_t nz,
                 const dracostem_options *options) {
    dracostem_image *raw = nullptr;
    dracostem_status status = dracostem_image_from_buffer(labels.data(), DRACOSTEM_SAMPLE_TYPE_U32, nx, ny, nz,
                                                          1.0, 1.0, 1.0, options, &raw);
    if (status != DRACOSTEM_STATUS_OK) {
        throw std::runtime_error(std::string(dracostem_status_str(status)) + ": " +
                                 dracostem_options_last_error(options));
    }
    return Image(raw);
}

/// Two unit cubes side by side (cells 2 and 3, exterior 1) as an external mesh: vertex
/// (i, j, k) of the 3x2x2 grid is i + 3 (j + 2 k); every quad is split into two triangles
/// whose orientation dracostem_mesh_orient fixes.
Mesh two_cubes(const dracostem_options *options) {
    std::vector<double> xyz;
    for (int k = 0; k < 2; ++k)
        for (int j = 0; j < 2; ++j)
            for (int i = 0; i < 3; ++i) xyz.insert(xyz.end(), {double(i), double(j), double(k)});
    auto v = [](int i, int j, int k) { return std::uint32_t(i + 3 * (j + 2 * k)); };
    std::vector<std::uint32_t> triangles, cells;
    auto quad = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d, std::uint32_t left,
                    std::uint32_t right) {
        triangles.insert(triangles.end(), {a, b, c, a, c, d});
        cells.insert(cells.end(), {left, right, left, right});
    };
    for (int cube = 0; cube < 2; ++cube) {
        std::uint32_t c = 2 + cube;
        int x0 = cube, x1 = cube + 1;
        quad(v(x0, 0, 0), v(x1, 0, 0), v(x1, 1, 0), v(x0, 1, 0), c, 1);  // z = 0
        quad(v(x0, 0, 1), v(x1, 0, 1), v(x1, 1, 1), v(x0, 1, 1), c, 1);  // z = 1
        quad(v(x0, 0, 0), v(x1, 0, 0), v(x1, 0, 1), v(x0, 0, 1), c, 1);  // y = 0
        quad(v(x0, 1, 0), v(x1, 1, 0), v(x1, 1, 1), v(x0, 1, 1), c, 1);  // y = 1
        int outer = cube == 0 ? 0 : 2;
        quad(v(outer, 0, 0), v(outer, 1, 0), v(outer, 1, 1), v(outer, 0, 1), c, 1);  // x = 0 or 2
    }
    quad(v(1, 0, 0), v(1, 1, 0), v(1, 1, 1), v(1, 0, 1), 2, 3);  // the shared wall x = 1
    dracostem_mesh *raw = nullptr;
    dracostem_status status = dracostem_mesh_from_arrays(xyz.data(), xyz.size() / 3, triangles.data(), cells.data(),
                                                         cells.size() / 2, 1, options, &raw);
    if (status != DRACOSTEM_STATUS_OK) {
        throw std::runtime_error(std::string(dracostem_status_str(status)) + ": " +
                                 dracostem_options_last_error(options));
    }
    return Mesh(raw);
}

/// Geometry queries on an external mesh, as a FEM code would read cell volumes and walls.
void check_two_cubes_geometry(const dracostem_options *options) {
    Mesh mesh = two_cubes(options);
    CHECK(dracostem_mesh_orient(mesh.get()) == DRACOSTEM_STATUS_OK);
    CHECK(dracostem_mesh_check(mesh.get()) == DRACOSTEM_STATUS_OK);
    const double *volumes = nullptr, *areas = nullptr, *barycenters = nullptr;
    const std::uint32_t *neighbours = nullptr;
    std::size_t count = 0;
    CHECK(dracostem_mesh_cell_geometry(mesh.get(), &volumes, &areas, &barycenters, &neighbours, &count) ==
          DRACOSTEM_STATUS_OK);
    CHECK(count == 2);
    for (std::size_t c = 0; c < count; ++c) {
        CHECK(std::fabs(volumes[c] - 1.0) < 1e-12);
        CHECK(std::fabs(areas[c] - 6.0) < 1e-12);
        CHECK(std::fabs(barycenters[3 * c] - (0.5 + double(c))) < 1e-12);
        CHECK(neighbours[c] == 1);
    }
    const std::uint32_t *pairs = nullptr;
    const double *wall_areas = nullptr, *normals = nullptr;
    std::size_t walls = 0;
    CHECK(dracostem_mesh_wall_geometry(mesh.get(), &pairs, &wall_areas, &normals, nullptr, &walls) ==
          DRACOSTEM_STATUS_OK);
    CHECK(walls == 3);
    bool shared_wall = false;
    for (std::size_t w = 0; w < walls; ++w) {
        if (pairs[2 * w] == 2 && pairs[2 * w + 1] == 3) {
            shared_wall = std::fabs(wall_areas[w] - 1.0) < 1e-12 && std::fabs(normals[3 * w] - 1.0) < 1e-12;
        }
    }
    CHECK(shared_wall);
    // Out-params stay untouched on failure: NULL mesh, and another handle type passed as a mesh.
    std::size_t untouched = 42;
    CHECK(dracostem_mesh_cell_geometry(nullptr, nullptr, nullptr, nullptr, nullptr, &untouched) ==
          DRACOSTEM_STATUS_NULL_ARGUMENT);
    const void *not_a_mesh = options;
    CHECK(dracostem_mesh_cell_geometry(static_cast<const dracostem_mesh *>(not_a_mesh), &volumes, nullptr, nullptr,
                                       nullptr, &untouched) == DRACOSTEM_STATUS_INVALID_HANDLE);
    CHECK(untouched == 42);
}

}  // namespace

int main() {
    CHECK(std::string(dracostem_version()) == DRACOSTEM_VERSION_STRING);

    // 32-bit labels above 65535, background 0 (so label 1 is a cell).
    const std::size_t nx = 5, ny = 4, nz = 3;
    std::vector<std::uint32_t> labels(nx * ny * nz, 0);
    for (std::size_t k = 0; k < nz; ++k)
        for (std::size_t j = 0; j < ny; ++j)
            for (std::size_t i = 1; i < nx; ++i) labels[i + nx * (j + ny * k)] = i < 3 ? 1u : 100000u;

    Options options = make_options();
    CHECK(dracostem_options_set_background(options.get(), 0) == DRACOSTEM_STATUS_OK);
    Image image = image_from(labels, nx, ny, nz, options.get());
    dracostem_image_summary info{};
    CHECK(dracostem_image_info(image.get(), &info) == DRACOSTEM_STATUS_OK);
    CHECK(info.cell_count == 2);
    CHECK(info.background == 0);
    CHECK(info.sample_type == DRACOSTEM_SAMPLE_TYPE_U32);

    // Errors surface as exceptions with the context message, never as aborts.
    bool threw = false;
    try {
        image_from(labels, nx, ny, 0, options.get());
    } catch (const std::runtime_error &e) {
        threw = std::strstr(e.what(), "contain a zero") != nullptr;
    }
    CHECK(threw);

    // enum values are fixed-width and keep their numbers.
    static_assert(sizeof(dracostem_status) == 4, "status is 32-bit");
    static_assert(DRACOSTEM_STATUS_PANIC == 99, "status values are fixed");

    check_two_cubes_geometry(options.get());

    if (failures) return 1;
    std::printf("capi_cpp: all checks passed\n");
    return 0;
}
