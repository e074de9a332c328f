// Common pieces of the comparison harness (issue 9): RAII handles over the dracostem C API,
// mesh arrays and their dump files, per-cell surfaces computed here (independently of the
// library), the library's measures read back through the C API, and small helpers.
//
// The harness uses the library only through its C API (include/dracostem.h).
#pragma once

#include "dracostem.h"

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace harness {

/// A failure of the harness itself or of a library call (message with context).
struct Error : std::runtime_error {
    using std::runtime_error::runtime_error;
};

[[noreturn]] void fail(const std::string &message);

/// Throws an Error naming `what` and the library's message when `status` is not OK.
void check(dracostem_status status, const std::string &what, const char *last_error);

struct OptionsDeleter {
    void operator()(dracostem_options *p) const { dracostem_options_free(p); }
};
struct ImageDeleter {
    void operator()(dracostem_image *p) const { dracostem_image_free(p); }
};
struct TissueDeleter {
    void operator()(dracostem_tissue *p) const { dracostem_tissue_free(p); }
};
struct MeshDeleter {
    void operator()(dracostem_mesh *p) const { dracostem_mesh_free(p); }
};
struct QualityDeleter {
    void operator()(dracostem_quality *p) const { dracostem_quality_free(p); }
};
using Options = std::unique_ptr<dracostem_options, OptionsDeleter>;
using Image = std::unique_ptr<dracostem_image, ImageDeleter>;
using Tissue = std::unique_ptr<dracostem_tissue, TissueDeleter>;
using Mesh = std::unique_ptr<dracostem_mesh, MeshDeleter>;
using Quality = std::unique_ptr<dracostem_quality, QualityDeleter>;

/// Options with `key=value` settings applied.
Options make_options(const std::vector<std::pair<std::string, std::string>> &settings = {});
/// Loads a label image (INR, INR.GZ, TIFF); fails naming the file when it is missing.
Image load_image(const std::string &path, const dracostem_options *options);
/// Analyses an image.
Tissue make_tissue(const dracostem_image *image, const dracostem_options *options);
dracostem_image_summary image_info(const dracostem_image *image);

/// A wall mesh as arrays: what dracostem_mesh_from_arrays takes and the views give back.
struct MeshArrays {
    std::vector<double> xyz;            // 3 per vertex, µm
    std::vector<std::uint32_t> tri;     // 3 per triangle
    std::vector<std::uint32_t> cells;   // 2 per triangle: normal from the first into the second
    std::uint32_t exterior = 1;
    std::size_t vertex_count() const { return xyz.size() / 3; }
    std::size_t triangle_count() const { return tri.size() / 3; }
    std::array<double, 3> point(std::uint32_t v) const { return {xyz[3 * v], xyz[3 * v + 1], xyz[3 * v + 2]}; }
};

/// Copies the arrays of a library mesh.
MeshArrays arrays_of(const dracostem_mesh *mesh);
/// A library mesh from arrays (dracostem_mesh_from_arrays).
Mesh mesh_from(const MeshArrays &arrays, const dracostem_options *options);
/// Binary dump of mesh arrays (exact doubles), so that the cross-checks read back the very
/// mesh the comparison run made.
void write_dump(const MeshArrays &arrays, const std::string &path);
MeshArrays read_dump(const std::string &path);

/// One cell's closed surface, computed here from the triangle labels alone: its triangles
/// (mesh indices, ascending) and the same triangles oriented outward (reversed where the
/// cell is the second label), and its vertices (ascending).
struct CellSurface {
    std::uint32_t label = 0;
    std::vector<std::uint32_t> triangles;
    std::vector<std::array<std::uint32_t, 3>> outward;
    std::vector<std::uint32_t> vertices;
};
/// Every cell's surface (labels ascending, the exterior excluded).
std::vector<CellSurface> cell_surfaces(const MeshArrays &arrays);

/// What the library reports about a mesh through the C API (copies of the views).
struct LibraryMeasures {
    std::vector<std::uint32_t> cell_labels;
    std::vector<double> cell_volumes, cell_areas, hull_volumes;
    std::vector<std::uint32_t> open_edges, pinched_edges, pinched_vertices;
    std::vector<std::uint32_t> surface_offsets, surface_vertices, surface_valences;
    std::vector<double> triangle_areas, triangle_angles;
    std::vector<std::uint32_t> edges, edge_triangle_counts;
    std::vector<double> edge_lengths;
    std::vector<std::uint32_t> vertex_valences;
    std::vector<std::uint32_t> crossing_pairs;  // 2 per pair
    /// Index of `label` in cell_labels, or -1.
    long cell_index(std::uint32_t label) const;
    /// Index of edge (a, b) in `edges`, or -1.
    long edge_index(std::uint32_t a, std::uint32_t b) const;
};
LibraryMeasures library_measures(const dracostem_mesh *mesh);

/// Closure status of a mesh's cells, from dracostem_mesh_cell_measures.
struct Closure {
    std::size_t cells = 0, open_cells = 0, pinched_cells = 0;
    std::size_t open_edges = 0, pinched_edges = 0, pinched_vertices = 0;
};
Closure closure_of(const dracostem_mesh *mesh);

/// |a − b| ≤ tol · max(|a|, |b|) (relative), with tol · floor as the absolute floor.
bool close_rel(double a, double b, double tol, double floor = 0.0);

/// Wall-clock seconds since construction.
class Stopwatch {
  public:
    Stopwatch() : start_(std::chrono::steady_clock::now()) {}
    double seconds() const {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    }

  private:
    std::chrono::steady_clock::time_point start_;
};

/// Collects failures of a cross-check: prints each (up to a limit) and counts them.
class Failures {
  public:
    explicit Failures(std::string check) : check_(std::move(check)) {}
    void add(const std::string &message);
    std::size_t count() const { return count_; }
    /// Prints the summary; returns the process exit code (0 when nothing failed).
    int finish(const std::string &summary) const;

  private:
    std::string check_;
    std::size_t count_ = 0;
};

/// The text of a double with 17 significant digits (exact round trip).
std::string exact(double x);

}  // namespace harness
