// IDRA (CGAL): CGAL Mesh_3 on the labelled image, its interface facets as a tissue mesh.
// One of the two CGAL translation units of the harness (about a minute and 3 GB to
// compile): keep CGAL Mesh_3 here only.
#include "baselines.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Image_3.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/make_mesh_3.h>

#include <cstring>
#include <map>
#include <sstream>

namespace harness {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Domain = CGAL::Labeled_mesh_domain_3<K>;
using Tr = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Sequential_tag>::type;
using C3t3 = CGAL::Mesh_complex_3_in_triangulation_3<Tr>;
using Criteria = CGAL::Mesh_criteria_3<Tr>;

/// The image as a CGAL Image_3 (which owns its buffer), copied through the C API in 16 bits
/// when the labels fit, else in 32.
CGAL::Image_3 cgal_image(const dracostem_image *image) {
    const dracostem_image_summary info = image_info(image);
    const std::size_t n = info.voxel_count;
    for (std::uint32_t width : {2u, 4u}) {
        _image *im = ::_createImage(info.shape[0], info.shape[1], info.shape[2], 1, info.voxel_size[0],
                                    info.voxel_size[1], info.voxel_size[2], width, WK_FIXED, SGN_UNSIGNED);
        if (im == nullptr) fail("CGAL _createImage failed");
        std::size_t count = 0;
        const dracostem_status status = dracostem_image_copy_labels(image, width, im->data, n, &count);
        if (status == DRACOSTEM_STATUS_OK && count == n) return CGAL::Image_3(im);
        ::_freeImage(im);
        if (status != DRACOSTEM_STATUS_INVALID_ARGUMENT || width == 4) {
            check(status, "dracostem_image_copy_labels", dracostem_image_last_error(image));
        }
    }
    fail("unreachable");
}

}  // namespace

BaselineMesh idra_cgal(const dracostem_image *image, const BaselineSizes &sizes) {
    namespace params = CGAL::parameters;
    const std::uint32_t background = image_info(image).background;
    CGAL::Image_3 cimage = cgal_image(image);
    // The background is CGAL's outside (subdomain 0); cells keep their label as index.
    auto to_subdomain = [background](int value) { return value == int(background) ? 0 : value; };
    Domain domain = Domain::create_labeled_image_mesh_domain(
        cimage, params::relative_error_bound = 1e-6, params::image_values_to_subdomain_indices = to_subdomain);
    Criteria criteria(params::facet_angle = 30, params::facet_size = sizes.edge,
                      params::facet_distance = sizes.facet_distance(), params::cell_radius_edge_ratio = 3,
                      params::cell_size = sizes.cell_size());
    // No perturb/exude: the mesh is then reproducible run to run.
    C3t3 c3t3 = CGAL::make_mesh_3<C3t3>(domain, criteria, params::no_perturb(), params::no_exude());

    const Tr &tr = c3t3.triangulation();
    BaselineMesh out;
    MeshArrays &a = out.arrays;
    a.exterior = background;
    std::map<Tr::Vertex_handle, std::uint32_t> index;
    auto vertex = [&](Tr::Vertex_handle v) {
        auto [it, added] = index.emplace(v, std::uint32_t(index.size()));
        if (added) {
            const K::Point_3 p = tr.geom_traits().construct_point_3_object()(v->point());
            a.xyz.insert(a.xyz.end(), {p.x(), p.y(), p.z()});
        }
        return it->second;
    };
    auto label_of = [&](Tr::Cell_handle c) {
        const int s = c3t3.is_in_complex(c) ? int(c3t3.subdomain_index(c)) : 0;
        return s == 0 ? background : std::uint32_t(s);
    };
    std::size_t same_label = 0;
    for (auto f = c3t3.facets_in_complex_begin(); f != c3t3.facets_in_complex_end(); ++f) {
        Tr::Facet facet = *f;
        // Facets on the triangulation's hull can come with the infinite cell: take the
        // finite one, whose fourth vertex orients the facet.
        if (tr.is_infinite(facet.first)) facet = tr.mirror_facet(facet);
        const Tr::Cell_handle c = facet.first;
        const int i = facet.second;
        const std::uint32_t la = label_of(c), lb = label_of(c->neighbor(i));
        if (la == lb) {
            ++same_label;
            continue;
        }
        Tr::Vertex_handle v[3];
        for (int k = 0, j = 0; k < 4; ++k) {
            if (k != i) v[j++] = c->vertex(k);
        }
        auto point = [&](Tr::Vertex_handle h) { return tr.geom_traits().construct_point_3_object()(h->point()); };
        // Normal out of c (label la) into its neighbour (lb): away from c's fourth vertex.
        if (CGAL::orientation(point(v[0]), point(v[1]), point(v[2]), point(c->vertex(i))) == CGAL::POSITIVE) {
            std::swap(v[1], v[2]);
        }
        for (auto h : v) a.tri.push_back(vertex(h));
        a.cells.insert(a.cells.end(), {la, lb});
    }
    std::ostringstream details;
    details << tr.number_of_vertices() << " triangulation vertices, " << c3t3.number_of_cells_in_complex()
            << " tetrahedra in the complex, " << c3t3.number_of_facets_in_complex() << " facets in the complex";
    if (same_label) details << " (" << same_label << " with one label on both sides, dropped)";
    out.details = details.str();
    return out;
}

}  // namespace harness
