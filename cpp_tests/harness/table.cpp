// Table 1 of the paper, reproduced on one image: every method's mesh, its quality
// estimators, closure defects, crossings, size and time, written as CSV and Markdown.
#include "table.hpp"

#include "baselines.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

namespace harness {

// ---- The rows of Table 1 ------------------------------------------------------------
// The STEM rows are compiled in when include/dracostem.h declares dracostem_mesh_enhance
// (CMake greps the header and defines DRACOSTEM_HARNESS_HAVE_STEM=1; override with
// -DDRACOSTEM_HARNESS_STEM=ON|OFF). A STEM row enhances a copy of its base row's mesh.
const std::vector<Method> &table_methods() {
    static const std::vector<Method> methods = {
        {"idra_cgal", "IDRA (CGAL)", Base::IdraCgal, false, false},
        {"idra_tetgen", "IDRA (TetGen)", Base::IdraTetgen, false, false},
#if DRACOSTEM_HARNESS_HAVE_STEM
        {"idra_stem_cgal", "IDRA-STEM (CGAL)", Base::IdraCgal, true, false},
        {"idra_stem_tetgen", "IDRA-STEM (TetGen)", Base::IdraTetgen, true, false},
#endif
        {"voronoi_star", "Voronoi (Star)", Base::Voronoi, false, true},
        {"draco_star", "DRACO (Star)", Base::Draco, false, true},
#if DRACOSTEM_HARNESS_HAVE_STEM
        {"draco_stem", "DRACO-STEM", Base::Draco, true, true},
#endif
    };
    return methods;
}

// The method whose meshes the OpenMesh / CGAL / TetGen cross-checks test: DRACO-STEM once
// STEM is there, DRACO (Star) until then (same code path, CMake passes the dump name).
const char *checked_method_key() {
#if DRACOSTEM_HARNESS_HAVE_STEM
    return "draco_stem";
#else
    return "draco_star";
#endif
}

const std::vector<Column> &estimator_columns() {
    static const std::vector<Column> columns = {
        {DRACOSTEM_ESTIMATOR_CELL_CONVEXITY, "Conv."},
        {DRACOSTEM_ESTIMATOR_EPIDERMIS_CELL_ANGLE, "Angle"},
        {DRACOSTEM_ESTIMATOR_CELL_CLIQUES, "Clique"},
        {DRACOSTEM_ESTIMATOR_IMAGE_ACCURACY, "Image acc."},
        {DRACOSTEM_ESTIMATOR_VERTEX_DISTANCE, "Image dist."},
        {DRACOSTEM_ESTIMATOR_CELL2_ADJACENCY, "2-adj."},
        {DRACOSTEM_ESTIMATOR_TRIANGLE_AREA_DEVIATION, "Area"},
        {DRACOSTEM_ESTIMATOR_TRIANGLE_ECCENTRICITY, "Tri. ecc."},
        {DRACOSTEM_ESTIMATOR_VERTEX_VALENCE, "Val."},
        {DRACOSTEM_ESTIMATOR_MESH_COMPLEXITY, "Mesh cplx."},
        {DRACOSTEM_ESTIMATOR_CELL_VOLUME_ERROR, "Vol. err."},
        {DRACOSTEM_ESTIMATOR_CELL4_ADJACENCY, "4-adj."},
    };
    return columns;
}

std::vector<std::string> csv_header() {
    std::vector<std::string> h = {"image", "method", "status"};
    for (const Column &c : estimator_columns()) {
        if (c.code == DRACOSTEM_ESTIMATOR_CELL_VOLUME_ERROR) h.push_back("mean"), h.push_back("min");
        h.push_back(dracostem_estimator_key(c.code));
    }
    for (const char *k : {"triangles", "cells", "triangles_per_cell", "pinched_cells", "open_cells",
                          "pinched_edges", "pinched_vertices", "open_edges", "crossing_pairs", "check",
                          "seconds", "quality_seconds"}) {
        h.push_back(k);
    }
    return h;
}

namespace {

std::string num(double x, int digits = 3) {
    if (!std::isfinite(x)) return "";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*f", digits, x);
    return buf;
}

/// CSV cell: quoted when it holds a comma or a quote.
std::string csv_cell(const std::string &s) {
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string out = "\"";
    for (char c : s) {
        if (c == '"') out += '"';
        out += c == '\n' ? ' ' : c;
    }
    return out + "\"";
}

struct Row {
    const Method *method = nullptr;
    std::string status = "ok";
    std::map<std::uint32_t, double> scores;
    double mean = NAN, min = NAN;
    std::size_t triangles = 0, cells = 0, crossings = 0;
    Closure closure;
    std::string check = "ok";
    double seconds = NAN, quality_seconds = NAN;
};

std::string first_line(const char *s, std::size_t limit = 160) {
    std::string t = s ? s : "";
    t = t.substr(0, t.find('\n'));
    if (t.size() > limit) t = t.substr(0, limit) + "...";
    return t;
}

/// Measures a finished mesh into its row.
void measure(Row &row, const dracostem_mesh *mesh, const dracostem_tissue *tissue, const dracostem_options *options) {
    dracostem_mesh_summary info{};
    check(dracostem_mesh_info(mesh, &info), "dracostem_mesh_info", dracostem_mesh_last_error(mesh));
    row.triangles = info.triangle_count;
    row.cells = info.cell_count;
    row.closure = closure_of(mesh);
    const dracostem_status status = dracostem_mesh_check(mesh);
    if (status != DRACOSTEM_STATUS_OK) row.check = first_line(dracostem_mesh_last_error(mesh));
    const std::uint32_t *pairs = nullptr;
    std::size_t np = 0;
    check(dracostem_mesh_crossing_pairs(mesh, &pairs, &np), "dracostem_mesh_crossing_pairs",
          dracostem_mesh_last_error(mesh));
    row.crossings = np;
    dracostem_quality *raw = nullptr;
    const dracostem_status qs = dracostem_quality_compute(mesh, nullptr, tissue, options, &raw);
    if (qs != DRACOSTEM_STATUS_OK) {
        row.status = std::string("quality failed: ") + first_line(dracostem_options_last_error(options));
        return;
    }
    Quality quality(raw);
    dracostem_quality_summary summary{};
    check(dracostem_quality_info(raw, &summary), "dracostem_quality_info", dracostem_quality_last_error(raw));
    row.mean = summary.mean;
    row.min = summary.min;
    row.quality_seconds = summary.seconds;
    for (const Column &c : estimator_columns()) {
        double v = NAN;
        check(dracostem_quality_get(raw, c.code, &v), std::string("estimator ") + dracostem_estimator_key(c.code),
              dracostem_quality_last_error(raw));
        row.scores[c.code] = v;
    }
}

}  // namespace

int run_table(const TableArgs &args) {
    Stopwatch total;
    // The table reports the crossing pairs STEM leaves (IDRA meshes may keep some) rather
    // than refusing such a mesh.
    Options options = make_options({{"stem_require_embedded", "false"}});
    Stopwatch load_clock;
    Image image = load_image(args.image, options.get());
    const double load_seconds = load_clock.seconds();
    const dracostem_image_summary info = image_info(image.get());
    Stopwatch analysis_clock;
    Tissue tissue = make_tissue(image.get(), options.get());
    const double analysis_seconds = analysis_clock.seconds();
    const BaselineSizes sizes = baseline_sizes(tissue.get());
    std::cout << "table1 " << args.name << ": " << args.image << "\n  " << info.shape[0] << "x" << info.shape[1]
              << "x" << info.shape[2] << " voxels of " << info.voxel_size[0] << " um, " << info.cell_count
              << " cells; load " << num(load_seconds, 2) << " s, analysis " << num(analysis_seconds, 2)
              << " s; baseline edge length h = " << num(sizes.edge, 3) << " um\n";

    std::vector<Row> rows;
    std::map<Base, MeshArrays> bases;  // each base mesh once, for its STEM row
    std::map<Base, double> base_seconds;
    std::map<Base, std::size_t> base_crossings;
    std::vector<std::string> notes;
    int failures = 0;
    for (const Method &method : table_methods()) {
        Row row;
        row.method = &method;
        try {
            Mesh mesh;
            Stopwatch clock;
            if (!method.stem || bases.count(method.base) == 0) {
                Stopwatch base_clock;
                MeshArrays arrays;
                if (method.base == Base::IdraCgal || method.base == Base::IdraTetgen) {
                    BaselineMesh b = method.base == Base::IdraCgal ? idra_cgal(image.get(), sizes)
                                                                   : idra_tetgen(image.get(), sizes);
                    notes.push_back(std::string(method.name) + ": " + b.details);
                    arrays = std::move(b.arrays);
                    mesh = mesh_from(arrays, options.get());
                } else {
                    Options o = make_options({{"method", method.base == Base::Voronoi ? "voronoi" : "draco"}});
                    dracostem_mesh *raw = nullptr;
                    check(dracostem_tissue_mesh(tissue.get(), o.get(), nullptr, nullptr, &raw),
                          "dracostem_tissue_mesh", dracostem_options_last_error(o.get()));
                    mesh.reset(raw);
                    arrays = arrays_of(raw);
                }
                base_seconds[method.base] = base_clock.seconds();
                bases[method.base] = std::move(arrays);
            }
            if (method.stem) {
                mesh = mesh_from(bases.at(method.base), options.get());
                Stopwatch stem_clock;
#if DRACOSTEM_HARNESS_HAVE_STEM
                check(dracostem_mesh_enhance(mesh.get(), tissue.get(), options.get(), nullptr, nullptr),
                      "dracostem_mesh_enhance", dracostem_mesh_last_error(mesh.get()));
#else
                fail("STEM rows need dracostem_mesh_enhance");
#endif
                row.seconds = base_seconds.at(method.base) + stem_clock.seconds();
            } else {
                row.seconds = clock.seconds();
            }
            if (args.dump) write_dump(arrays_of(mesh.get()), args.outdir + "/" + args.name + "." + method.key + ".dsm");
            measure(row, mesh.get(), tissue.get(), options.get());
        } catch (const std::exception &e) {
            row.status = std::string("failed: ") + e.what();
        }
        // What the library's own meshes must satisfy, whatever the baselines do.
        std::vector<std::string> broken;
        if (row.status != "ok" && (method.ours || !method.stem)) broken.push_back(row.status);
        if (row.status == "ok") {
            for (const auto &[code, v] : row.scores) {
                if (!(v >= 0.0 && v <= 1.0)) broken.push_back(std::string(dracostem_estimator_key(code)) + " = " + num(v, 6));
            }
            if (row.cells * 2 < info.cell_count) broken.push_back("fewer than half of the image cells meshed");
            if (method.ours) {
                if (row.check != "ok") broken.push_back("invariant check: " + row.check);
                if (row.closure.open_cells) broken.push_back("open cells");
            }
            if (!method.stem) base_crossings[method.base] = row.crossings;
            // STEM must leave no crossing where its base mesh had none. Where the base came
            // tangled (p194-t2's DRACO mesh) the count is reported, not required to be 0
            // (README, "Known limits").
            if (method.ours && method.stem && base_crossings.count(method.base) &&
                base_crossings.at(method.base) == 0 && row.crossings > 0)
                broken.push_back("STEM left " + std::to_string(row.crossings) +
                                 " crossing triangle pairs on an embedded base mesh");
        }
        for (const std::string &b : broken) {
            std::cerr << "table1 " << args.name << ": " << method.name << ": " << b << "\n";
            ++failures;
        }
        rows.push_back(std::move(row));
    }

    // CSV.
    const std::string stem = args.outdir + "/table1_" + args.name;
    std::ofstream csv(stem + ".csv", std::ios::trunc);
    const std::vector<std::string> header = csv_header();
    for (std::size_t i = 0; i < header.size(); ++i) csv << (i ? "," : "") << header[i];
    csv << "\n";
    for (const Row &r : rows) {
        std::vector<std::string> cells = {args.name, r.method->name, r.status};
        for (const Column &c : estimator_columns()) {
            if (c.code == DRACOSTEM_ESTIMATOR_CELL_VOLUME_ERROR) cells.push_back(exact(r.mean)), cells.push_back(exact(r.min));
            auto it = r.scores.find(c.code);
            cells.push_back(it == r.scores.end() ? "" : exact(it->second));
        }
        const double per_cell = r.cells ? double(r.triangles) / double(r.cells) : NAN;
        for (const std::string &s :
             {std::to_string(r.triangles), std::to_string(r.cells), num(per_cell, 1),
              std::to_string(r.closure.pinched_cells), std::to_string(r.closure.open_cells),
              std::to_string(r.closure.pinched_edges), std::to_string(r.closure.pinched_vertices),
              std::to_string(r.closure.open_edges), std::to_string(r.crossings), r.check, num(r.seconds, 2),
              num(r.quality_seconds, 2)}) {
            cells.push_back(s);
        }
        for (std::size_t i = 0; i < cells.size(); ++i) csv << (i ? "," : "") << csv_cell(cells[i]);
        csv << "\n";
    }
    if (!csv) fail("writing " + stem + ".csv failed");

    // Markdown.
    std::ostringstream md;
    md << "### " << args.name << "\n\n`" << args.image << "`: " << info.shape[0] << "×" << info.shape[1] << "×"
       << info.shape[2] << " voxels of " << info.voxel_size[0] << " µm, " << info.cell_count
       << " cells; load " << num(load_seconds, 2) << " s, analysis " << num(analysis_seconds, 2)
       << " s; baseline edge length h = " << num(sizes.edge, 3) << " µm (facet distance h/3, cell size 10h/3).\n\n";
    md << "| Method |";
    for (const Column &c : estimator_columns()) {
        if (c.code == DRACOSTEM_ESTIMATOR_CELL_VOLUME_ERROR) md << " Mean | Min |";
        md << " " << c.title << " |";
    }
    md << " Triangles | Tri./cell | Pinched / open cells | Crossing pairs | s |\n|---|";
    for (std::size_t i = 0; i < estimator_columns().size() + 2 + 5; ++i) md << "---:|";
    md << "\n";
    for (const Row &r : rows) {
        md << "| " << r.method->name << " |";
        if (r.status != "ok") {
            md << " " << r.status << " |\n";
            continue;
        }
        for (const Column &c : estimator_columns()) {
            if (c.code == DRACOSTEM_ESTIMATOR_CELL_VOLUME_ERROR) md << " " << num(r.mean) << " | " << num(r.min) << " |";
            md << " " << num(r.scores.at(c.code)) << " |";
        }
        md << " " << r.triangles << " | " << num(double(r.triangles) / double(r.cells), 1) << " | "
           << r.closure.pinched_cells << " / " << r.closure.open_cells << " | " << r.crossings << " | "
           << num(r.seconds, 1) << " |\n";
    }
    md << "\n";
    for (const Row &r : rows) {
        if (r.status == "ok" && r.check != "ok") md << "- " << r.method->name << ": `dracostem_mesh_check`: " << r.check << "\n";
    }
    md << "- s: seconds to make the mesh from the analysed tissue (the IDRA rows: from the image, extraction "
          "and dracostem_mesh_from_arrays included; STEM rows: their base mesh plus the enhancement), on the "
          "machine that ran the test. Pinched cells: an edge used by more than two of the cell's triangles or a "
          "vertex where its surface touches itself; open cells: an edge used an odd number of times.\n";
    for (const std::string &n : notes) md << "- " << n << "\n";
    md << "- Whole run: " << num(total.seconds(), 1) << " s.\n";
    std::ofstream(stem + ".md", std::ios::trunc) << md.str();
    std::cout << md.str();
    if (failures) {
        std::cerr << "table1 " << args.name << ": " << failures << " problem(s), see above\n";
        return 1;
    }
    return 0;
}

BaselineSizes baseline_sizes(const dracostem_tissue *tissue) {
    const std::uint32_t *labels = nullptr;
    std::size_t n = 0;
    check(dracostem_tissue_cells(tissue, &labels, &n), "dracostem_tissue_cells", dracostem_tissue_last_error(tissue));
    std::vector<double> volumes;
    for (std::size_t i = 0; i < n; ++i) {
        dracostem_cell_info cell{};
        check(dracostem_tissue_cell(tissue, labels[i], &cell), "dracostem_tissue_cell",
              dracostem_tissue_last_error(tissue));
        volumes.push_back(cell.volume);
    }
    if (volumes.empty()) fail("the tissue has no cells");
    std::nth_element(volumes.begin(), volumes.begin() + long(volumes.size() / 2), volumes.end());
    BaselineSizes sizes;
    sizes.edge = 0.207 * std::cbrt(volumes[volumes.size() / 2]);
    return sizes;
}

}  // namespace harness
