// The Table 1 report: per-image CSV files (from `harness table`) merged into one CSV and
// one Markdown file, the README's table for one image next to the paper's values, and the
// SVG spider plot of that image's methods.
#include "table.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

namespace harness {
namespace {

using Record = std::map<std::string, std::string>;

std::vector<std::string> split_csv_line(const std::string &line) {
    std::vector<std::string> out;
    std::string cell;
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
        const char c = line[i];
        if (quoted) {
            if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
                cell += '"';
                ++i;
            } else if (c == '"') {
                quoted = false;
            } else {
                cell += c;
            }
        } else if (c == '"') {
            quoted = true;
        } else if (c == ',') {
            out.push_back(cell);
            cell.clear();
        } else {
            cell += c;
        }
    }
    out.push_back(cell);
    return out;
}

std::vector<Record> read_csv(const std::string &path, std::string &header_line) {
    std::ifstream in(path);
    if (!in) fail("cannot read " + path + " (made by the table1_* tests)");
    std::string line;
    if (!std::getline(in, line)) fail(path + " is empty");
    header_line = line;
    const std::vector<std::string> header = split_csv_line(line);
    if (header != csv_header()) fail(path + ": unexpected CSV header");
    std::vector<Record> rows;
    while (std::getline(in, line)) {
        if (line.empty()) continue;
        const std::vector<std::string> cells = split_csv_line(line);
        if (cells.size() != header.size()) fail(path + ": a row has " + std::to_string(cells.size()) + " cells");
        Record r;
        for (std::size_t i = 0; i < header.size(); ++i) r[header[i]] = cells[i];
        rows.push_back(std::move(r));
    }
    return rows;
}

double value(const Record &r, const std::string &key) {
    auto it = r.find(key);
    if (it == r.end() || it->second.empty()) return NAN;
    return std::strtod(it->second.c_str(), nullptr);
}

std::string num(double x, int digits = 3) {
    if (!std::isfinite(x)) return "–";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*f", digits, x);
    return buf;
}

/// The paper's Table 1 (means over its dataset): the ten estimators, mean, min.
struct PaperRow {
    const char *name;
    double v[12];
};
const PaperRow kPaper[] = {
    {"IDRA", {0.526, 0.671, 0.872, 0.928, 0.634, 0.89, 1.0, 0.92, 0.888, 0.868, 0.82, 0.526}},
    {"IDRA-STEM", {0.794, 0.828, 0.872, 0.844, 1.0, 0.89, 0.999, 0.863, 0.845, 0.868, 0.881, 0.794}},
    {"Voronoi (Star)", {0.679, 0.889, 1.0, 0.677, 0.565, 0.748, 0.816, 0.682, 0.778, 1.0, 0.783, 0.564}},
    {"DRACO (Star)", {0.824, 0.898, 1.0, 0.79, 1.0, 0.874, 0.782, 0.703, 0.784, 1.0, 0.865, 0.702}},
    {"DRACO-STEM", {0.897, 0.916, 1.0, 0.836, 1.0, 0.874, 0.994, 0.788, 0.859, 1.0, 0.916, 0.788}},
};

/// The paper row a method is compared with.
const PaperRow *paper_row(const std::string &method) {
    std::string base = method;
    if (method.rfind("IDRA-STEM", 0) == 0) base = "IDRA-STEM";
    else if (method.rfind("IDRA", 0) == 0) base = "IDRA";
    for (const PaperRow &p : kPaper) {
        if (base == p.name) return &p;
    }
    return nullptr;
}

/// The ten estimator keys in the paper's order, then mean and min.
std::vector<std::string> ten_keys() {
    std::vector<std::string> keys;
    for (const Column &c : estimator_columns()) {
        if (c.code < 10) keys.push_back(dracostem_estimator_key(c.code));
    }
    return keys;
}

const char *kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"};

std::string spider_svg(const std::string &image, const std::vector<const Record *> &rows) {
    const double cx = 400, cy = 330, radius = 210, width = 1060, height = 660;
    const std::vector<std::string> keys = ten_keys();
    auto point = [&](std::size_t i, double v) {
        const double a = -M_PI / 2 + double(i) * 2 * M_PI / 10;
        return std::make_pair(cx + radius * v * std::cos(a), cy + radius * v * std::sin(a));
    };
    auto ring = [&](double v) {
        std::ostringstream s;
        for (std::size_t i = 0; i < 10; ++i) {
            auto [x, y] = point(i, v);
            s << (i ? " " : "") << num(x, 1) << "," << num(y, 1);
        }
        return s.str();
    };
    std::ostringstream svg;
    svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
        << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"DejaVu Sans, Arial, sans-serif\">\n"
        << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        << "<text x=\"20\" y=\"30\" font-size=\"18\" font-weight=\"bold\" fill=\"#222\">Table 1 on " << image
        << ": the ten estimators of each method</text>\n";
    for (int k = 1; k <= 5; ++k) {
        svg << "<polygon points=\"" << ring(0.2 * k) << "\" fill=\"none\" stroke=\"#cccccc\" stroke-width=\"1\"/>\n";
    }
    svg << "<polygon points=\"" << ring(0.8)
        << "\" fill=\"none\" stroke=\"#555555\" stroke-width=\"1.5\" stroke-dasharray=\"6,4\"/>\n";
    const char *titles[10] = {"Cell convexity", "Epidermis cell angle", "Cell cliques", "Image accuracy",
                              "Vertex distance", "Cell 2-adjacency", "Triangle area deviation",
                              "Triangle eccentricity", "Vertex valence", "Mesh complexity"};
    for (std::size_t i = 0; i < 10; ++i) {
        auto [x, y] = point(i, 1.0);
        svg << "<line x1=\"" << cx << "\" y1=\"" << cy << "\" x2=\"" << num(x, 1) << "\" y2=\"" << num(y, 1)
            << "\" stroke=\"#bbbbbb\" stroke-width=\"1\"/>\n";
        auto [lx, ly] = point(i, 1.09);
        const char *anchor = std::fabs(lx - cx) < 5 ? "middle" : (lx > cx ? "start" : "end");
        const double dy = ly > cy + 5 ? 10 : (ly < cy - 5 ? -2 : 4);
        svg << "<text x=\"" << num(lx, 1) << "\" y=\"" << num(ly + dy, 1) << "\" font-size=\"14\" text-anchor=\""
            << anchor << "\" fill=\"#222222\">" << titles[i] << "</text>\n";
    }
    for (std::size_t m = 0; m < rows.size(); ++m) {
        const char *colour = kPalette[m % 8];
        std::ostringstream pts;
        for (std::size_t i = 0; i < 10; ++i) {
            double v = value(*rows[m], keys[i]);
            v = std::isfinite(v) ? std::min(1.0, std::max(0.0, v)) : 0.0;
            auto [x, y] = point(i, v);
            pts << (i ? " " : "") << num(x, 1) << "," << num(y, 1);
        }
        svg << "<polygon points=\"" << pts.str() << "\" fill=\"" << colour << "\" fill-opacity=\"0.10\" stroke=\""
            << colour << "\" stroke-width=\"2.5\" stroke-linejoin=\"round\"/>\n";
    }
    double y = 80;
    svg << "<text x=\"760\" y=\"" << y << "\" font-size=\"16\" font-weight=\"bold\" fill=\"#222\">Method (mean / min)</text>\n";
    y += 30;
    for (std::size_t m = 0; m < rows.size(); ++m) {
        const char *colour = kPalette[m % 8];
        svg << "<rect x=\"760\" y=\"" << y - 13 << "\" width=\"16\" height=\"16\" fill=\"" << colour
            << "\" fill-opacity=\"0.5\" stroke=\"" << colour << "\" stroke-width=\"2\"/>\n"
            << "<text x=\"784\" y=\"" << y << "\" font-size=\"14\" fill=\"#222\">" << rows[m]->at("method") << "  "
            << num(value(*rows[m], "mean")) << " / " << num(value(*rows[m], "min")) << "</text>\n";
        y += 26;
    }
    svg << "<line x1=\"760\" y1=\"" << y - 5 << "\" x2=\"776\" y2=\"" << y - 5
        << "\" stroke=\"#555\" stroke-width=\"1.5\" stroke-dasharray=\"6,4\"/>\n<text x=\"784\" y=\"" << y
        << "\" font-size=\"14\" fill=\"#222\">0.8 target (the authors' plots)</text>\n</svg>\n";
    return svg.str();
}

}  // namespace

int run_report(const std::string &outdir, const std::string &readme_image, const std::vector<std::string> &csvs) {
    std::vector<Record> all;
    std::string header_line;
    for (const std::string &path : csvs) {
        std::vector<Record> rows = read_csv(path, header_line);
        if (rows.empty()) fail(path + " has no rows");
        all.insert(all.end(), rows.begin(), rows.end());
    }
    // The merged CSV, in input order.
    {
        std::ofstream out(outdir + "/table1.csv", std::ios::trunc);
        out << header_line << "\n";
        for (const std::string &path : csvs) {
            std::ifstream in(path);
            std::string line;
            std::getline(in, line);
            while (std::getline(in, line)) {
                if (!line.empty()) out << line << "\n";
            }
        }
    }
    // All images, Markdown: the per-image tables concatenated.
    {
        std::ofstream out(outdir + "/table1.md", std::ios::trunc);
        out << "## Table 1 reproduced\n\n";
        for (const std::string &path : csvs) {
            std::string md = path.substr(0, path.size() - 4) + ".md";
            std::ifstream in(md);
            if (!in) fail("cannot read " + md);
            out << in.rdbuf() << "\n";
        }
    }
    // The README table: the image's rows, each followed by the paper's row it corresponds to.
    std::vector<const Record *> rows;
    for (const Record &r : all) {
        if (r.at("image") == readme_image) rows.push_back(&r);
    }
    if (rows.empty()) fail("no rows for image " + readme_image);
    const std::vector<std::string> keys = ten_keys();
    std::ostringstream md;
    md << "| Method | Conv. | Angle | Clique | Image acc. | Image dist. | 2-adj. | Area | Tri. ecc. | Val. | "
          "Mesh cplx. | **Mean** | **Min** | Vol. err. | 4-adj. | Triangles | Tri./cell | Pinched / open cells | "
          "Crossing pairs | s |\n|---|";
    for (int i = 0; i < 19; ++i) md << "---:|";
    md << "\n";
    std::map<const PaperRow *, bool> shown;
    for (const Record *r : rows) {
        md << "| " << r->at("method") << " |";
        if (r->at("status") != "ok") {
            md << " " << r->at("status") << " |\n";
            continue;
        }
        for (const std::string &k : keys) md << " " << num(value(*r, k)) << " |";
        md << " **" << num(value(*r, "mean")) << "** | **" << num(value(*r, "min")) << "** | "
           << num(value(*r, "cell_volume_error")) << " | " << num(value(*r, "cell_4_adjacency")) << " | "
           << r->at("triangles") << " | " << r->at("triangles_per_cell") << " | " << r->at("pinched_cells") << " / "
           << r->at("open_cells") << " | " << r->at("crossing_pairs") << " | " << r->at("seconds") << " |\n";
        const PaperRow *p = paper_row(r->at("method"));
        if (p && !shown[p]) {
            shown[p] = true;
            md << "| *paper: " << p->name << "* |";
            for (int i = 0; i < 10; ++i) md << " *" << num(p->v[i]) << "* |";
            md << " ***" << num(p->v[10]) << "*** | ***" << num(p->v[11]) << "*** | | | | | | | |\n";
        }
    }
    std::ofstream(outdir + "/table1_readme.md", std::ios::trunc) << md.str();
    const std::string svg_path = outdir + "/table1_spider_" + readme_image + ".svg";
    std::ofstream(svg_path, std::ios::trunc) << spider_svg(readme_image, rows);
    std::cout << md.str() << "\nwritten: " << outdir << "/table1.csv, table1.md, table1_readme.md, " << svg_path
              << "\n";
    return 0;
}

}  // namespace harness
