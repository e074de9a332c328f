// Table 1 of the paper reproduced on one image (see table.cpp), and the report that turns
// the per-image CSV files into the README's table and the spider plot (report.cpp).
#pragma once

#include "harness.hpp"

#include <string>
#include <vector>

#ifndef DRACOSTEM_HARNESS_HAVE_STEM
#define DRACOSTEM_HARNESS_HAVE_STEM 0
#endif

namespace harness {

/// How a row's mesh is made before any STEM enhancement.
enum class Base { IdraCgal, IdraTetgen, Voronoi, Draco };

/// One row of Table 1.
struct Method {
    const char *key;   // file-name key: idra_cgal, draco_star, ...
    const char *name;  // the row title
    Base base;
    bool stem;  // enhanced by dracostem_mesh_enhance
    bool ours;  // made by the library (its invariants are required)
};

/// The rows, in Table 1 order (STEM rows only when the library has STEM).
const std::vector<Method> &table_methods();
/// The key of the method the cross-checks test (draco_stem with STEM, else draco_star).
const char *checked_method_key();

/// One estimator column: its code and short title.
struct Column {
    std::uint32_t code;
    const char *title;
};
/// The ten estimators in the paper's order, then cell volume error and cell 4-adjacency.
const std::vector<Column> &estimator_columns();
/// The CSV header (shared by the writer and the report).
std::vector<std::string> csv_header();

struct TableArgs {
    std::string image, name, outdir;
    bool dump = false;  // also write each mesh as NAME.KEY.dsm for the cross-checks
};
/// Runs every method on one image; writes OUTDIR/table1_NAME.csv and .md. Returns the exit
/// code: 1 when a method of the library fails its requirements or a baseline cannot run.
int run_table(const TableArgs &args);

/// Merges per-image CSV files into OUTDIR/table1.csv and table1.md, and writes the README
/// table of `readme_image` next to the paper's values (table1_readme.md) and its spider plot
/// (table1_spider_<image>.svg).
int run_report(const std::string &outdir, const std::string &readme_image, const std::vector<std::string> &csvs);

}  // namespace harness
