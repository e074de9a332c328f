// C++17 test of the dracostem C API through small RAII wrappers (unique_ptr deleters),
// as a C++ FEM code would use it.
#include "dracostem.h"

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
using Options = std::unique_ptr<dracostem_options, OptionsDeleter>;
using Image = std::unique_ptr<dracostem_image, ImageDeleter>;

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

    if (failures) return 1;
    std::printf("capi_cpp: all checks passed\n");
    return 0;
}
