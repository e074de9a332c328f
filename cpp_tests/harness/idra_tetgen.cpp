// IDRA (TetGen): Delaunay refinement of points sampled in the tissue, tetrahedra labelled
// by the image at their centroid, faces between different labels kept. libtet (AGPL) is
// linked into this test binary only, never into the library.
#define TETLIBRARY
#include <tetgen.h>

#include "baselines.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_map>

namespace harness {

std::vector<std::uint32_t> image_labels_u32(const dracostem_image *image) {
    const dracostem_image_summary info = image_info(image);
    std::vector<std::uint32_t> labels(info.voxel_count);
    std::size_t count = 0;
    check(dracostem_image_copy_labels(image, DRACOSTEM_SAMPLE_TYPE_U32, labels.data(), labels.size(), &count),
          "dracostem_image_copy_labels", dracostem_image_last_error(image));
    return labels;
}

namespace {

/// The label volume with its geometry: voxel (i, j, k) is centred at (i·vx, j·vy, k·vz).
struct Volume {
    dracostem_image_summary info;
    std::vector<std::uint32_t> labels;

    /// The label of the voxel nearest to p; the background outside the image.
    std::uint32_t at(const double p[3]) const {
        std::size_t idx[3];
        for (int a = 0; a < 3; ++a) {
            const double f = std::floor(p[a] / info.voxel_size[a] + 0.5);
            if (f < 0 || f >= double(info.shape[a])) return info.background;
            idx[a] = std::size_t(f);
        }
        return labels[idx[0] + info.shape[0] * (idx[1] + info.shape[1] * idx[2])];
    }
};

/// A small deterministic generator (splitmix64) for the jitter: the same points on every
/// platform, unlike the distributions of <random>.
struct Jitter {
    std::uint64_t state;
    double next() {  // uniform in [-0.5, 0.5)
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        z ^= z >> 31;
        return double(z >> 11) / double(1ull << 53) - 0.5;
    }
};

double orient(const double *a, const double *b, const double *c, const double *d) {
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double w[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
    return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

}  // namespace

BaselineMesh idra_tetgen(const dracostem_image *image, const BaselineSizes &sizes) {
    Volume vol{image_info(image), image_labels_u32(image)};
    const std::uint32_t bg = vol.info.background;
    const double h = sizes.edge;
    // The image's extent (voxel centres ± half a voxel), the box of the PLC.
    double lo[3], hi[3];
    std::size_t m[3];
    for (int a = 0; a < 3; ++a) {
        lo[a] = -0.5 * vol.info.voxel_size[a];
        hi[a] = (double(vol.info.shape[a]) - 0.5) * vol.info.voxel_size[a];
        m[a] = std::max<std::size_t>(1, std::size_t(std::ceil((hi[a] - lo[a]) / h)));
    }
    // Jittered grid (0.3 step), each point labelled; kept inside the tissue and one grid
    // step around it (so that the tissue surface lies between kept points).
    Jitter jitter{0x1D4A5EEDull};
    const std::size_t n_grid = m[0] * m[1] * m[2];
    std::vector<double> grid(3 * n_grid);
    std::vector<char> inside(n_grid);
    for (std::size_t k = 0; k < m[2]; ++k) {
        for (std::size_t j = 0; j < m[1]; ++j) {
            for (std::size_t i = 0; i < m[0]; ++i) {
                const std::size_t g = i + m[0] * (j + m[1] * k);
                const std::size_t ijk[3] = {i, j, k};
                for (int a = 0; a < 3; ++a) {
                    const double step = (hi[a] - lo[a]) / double(m[a]);
                    grid[3 * g + a] = lo[a] + (double(ijk[a]) + 0.5 + 0.6 * jitter.next()) * step;
                }
                inside[g] = vol.at(&grid[3 * g]) != bg;
            }
        }
    }
    tetgenio in, out;
    std::vector<double> points;
    for (std::size_t k = 0; k < m[2]; ++k) {
        for (std::size_t j = 0; j < m[1]; ++j) {
            for (std::size_t i = 0; i < m[0]; ++i) {
                const std::size_t g = i + m[0] * (j + m[1] * k);
                bool keep = inside[g];
                const long ijk[3] = {long(i), long(j), long(k)};
                for (int a = 0; a < 3 && !keep; ++a) {
                    for (long d : {-1L, 1L}) {
                        long n[3] = {ijk[0], ijk[1], ijk[2]};
                        n[a] += d;
                        if (n[a] < 0 || n[a] >= long(m[a])) continue;
                        keep = keep || inside[std::size_t(n[0]) + m[0] * (std::size_t(n[1]) + m[1] * std::size_t(n[2]))];
                    }
                }
                if (keep) points.insert(points.end(), &grid[3 * g], &grid[3 * g + 3]);
            }
        }
    }
    const std::size_t sampled = points.size() / 3;
    // The 8 box corners and its 6 faces make the PLC; the samples are isolated vertices.
    for (int c = 0; c < 8; ++c) {
        points.insert(points.end(), {c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]});
    }
    in.firstnumber = 0;
    in.numberofpoints = int(points.size() / 3);
    in.pointlist = new REAL[points.size()];
    std::copy(points.begin(), points.end(), in.pointlist);
    const int b = int(sampled);
    const int quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
    in.numberoffacets = 6;
    in.facetlist = new tetgenio::facet[6];
    for (int f = 0; f < 6; ++f) {
        tetgenio::facet &facet = in.facetlist[f];
        facet.numberofpolygons = 1;
        facet.polygonlist = new tetgenio::polygon[1];
        facet.numberofholes = 0;
        facet.holelist = nullptr;
        facet.polygonlist[0].numberofvertices = 4;
        facet.polygonlist[0].vertexlist = new int[4];
        for (int c = 0; c < 4; ++c) facet.polygonlist[0].vertexlist[c] = b + quads[f][c];
    }
    char switches[] = "pq1.4zQn";
    try {
        tetrahedralize(switches, &in, &out);
    } catch (int code) {
        fail("TetGen failed with code " + std::to_string(code));
    }
    if (out.numberoftetrahedra <= 0 || out.numberofcorners != 4 || out.neighborlist == nullptr) {
        fail("TetGen produced no tetrahedra");
    }
    const std::size_t nt = std::size_t(out.numberoftetrahedra);
    const int *tets = out.tetrahedronlist;
    const double *xyz = out.pointlist;
    std::vector<std::uint32_t> label(nt);
    for (std::size_t t = 0; t < nt; ++t) {
        double c[3] = {0, 0, 0};
        for (int k = 0; k < 4; ++k) {
            for (int a = 0; a < 3; ++a) c[a] += 0.25 * xyz[3 * tets[4 * t + k] + a];
        }
        label[t] = vol.at(c);
    }
    BaselineMesh result;
    MeshArrays &a = result.arrays;
    a.exterior = bg;
    std::unordered_map<int, std::uint32_t> index;
    auto vertex = [&](int v) {
        auto [it, added] = index.emplace(v, std::uint32_t(index.size()));
        if (added) a.xyz.insert(a.xyz.end(), &xyz[3 * v], &xyz[3 * v + 3]);
        return it->second;
    };
    std::size_t mismatched = 0;
    for (std::size_t t = 0; t < nt; ++t) {
        const std::uint32_t lt = label[t];
        if (lt == bg) continue;
        for (int i = 0; i < 4; ++i) {
            const int n = out.neighborlist[4 * t + i];
            const std::uint32_t ln = n < 0 ? bg : label[std::size_t(n)];
            if (ln == lt || (ln != bg && ln < lt)) continue;
            int f[3];
            for (int k = 0, j = 0; k < 4; ++k) {
                if (k != i) f[j++] = tets[4 * t + k];
            }
            if (n >= 0) {
                // TetGen's neighbour i is opposite corner i: the face is shared.
                const int *nb = &tets[4 * std::size_t(n)];
                for (int v : f) mismatched += std::find(nb, nb + 4, v) == nb + 4;
            }
            // Normal out of t (label lt) into its neighbour: away from corner i.
            if (orient(&xyz[3 * f[0]], &xyz[3 * f[1]], &xyz[3 * f[2]], &xyz[3 * tets[4 * t + i]]) > 0) {
                std::swap(f[1], f[2]);
            }
            for (int v : f) a.tri.push_back(vertex(v));
            a.cells.insert(a.cells.end(), {lt, ln});
        }
    }
    if (mismatched) fail("TetGen neighbour list does not follow the opposite-corner convention");
    std::ostringstream details;
    details << sampled << " sampled points, " << out.numberofpoints << " TetGen vertices, " << nt << " tetrahedra";
    result.details = details.str();
    return result;
}

}  // namespace harness
