/* C11 test of the dracostem C API: statuses, options, images from a buffer built here,
 * error messages, handle checks. Plain assert-style checks, no framework. */
#include "dracostem.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int failures = 0;

#define CHECK(cond)                                                                \
    do {                                                                           \
        if (!(cond)) {                                                             \
            fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
            failures++;                                                            \
        }                                                                          \
    } while (0)

#define CHECK_STATUS(call, expected)                                               \
    do {                                                                           \
        dracostem_status got_ = (call);                                            \
        if (got_ != (expected)) {                                                  \
            fprintf(stderr, "%s:%d: %s returned %d (%s), expected %d\n", __FILE__,  \
                    __LINE__, #call, (int)got_, dracostem_status_str(got_),        \
                    (int)(expected));                                              \
            failures++;                                                            \
        }                                                                          \
    } while (0)

enum { NX = 8, NY = 6, NZ = 4 };

/* Background 1 at x = 0; cells 2 (z < 2) and 3 (z >= 2) fill the rest. */
static void fill_labels(uint16_t *labels) {
    for (int k = 0; k < NZ; k++)
        for (int j = 0; j < NY; j++)
            for (int i = 0; i < NX; i++)
                labels[i + NX * (j + NY * k)] = (uint16_t)(i == 0 ? 1 : (k < 2 ? 2 : 3));
}

static void test_version_and_statuses(void) {
    CHECK(strcmp(dracostem_version(), DRACOSTEM_VERSION_STRING) == 0);
    CHECK(dracostem_version_number() == DRACOSTEM_VERSION_NUMBER);
    CHECK(DRACOSTEM_VERSION_NUMBER ==
          DRACOSTEM_VERSION_MAJOR * 10000 + DRACOSTEM_VERSION_MINOR * 100 + DRACOSTEM_VERSION_PATCH);
    CHECK(strcmp(dracostem_status_str(DRACOSTEM_STATUS_OK), "success") == 0);
    CHECK(strcmp(dracostem_status_str(12345), "unknown status") == 0);
    CHECK(sizeof(dracostem_status) == 4);
    CHECK(sizeof(dracostem_sample_type) == 4);
}

static void test_options(void) {
    dracostem_options *options = NULL;
    CHECK_STATUS(dracostem_options_new(&options), DRACOSTEM_STATUS_OK);
    CHECK(options != NULL);
    CHECK_STATUS(dracostem_options_set(options, "seed", "7"), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_options_set(options, "no_such_key", "1"), DRACOSTEM_STATUS_INVALID_ARGUMENT);
    CHECK(strstr(dracostem_options_last_error(options), "no_such_key") != NULL);
    CHECK_STATUS(dracostem_options_set(options, NULL, "1"), DRACOSTEM_STATUS_NULL_ARGUMENT);
    CHECK_STATUS(dracostem_options_set_voxel_size(options, 0.0, 1.0, 1.0), DRACOSTEM_STATUS_INVALID_ARGUMENT);
    CHECK_STATUS(dracostem_options_free(options), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_options_free(options), DRACOSTEM_STATUS_INVALID_HANDLE);
    CHECK_STATUS(dracostem_options_free(NULL), DRACOSTEM_STATUS_OK);
}

static void test_image_from_buffer(void) {
    uint16_t *labels = malloc(sizeof(uint16_t) * NX * NY * NZ);
    CHECK(labels != NULL);
    if (!labels) return;
    fill_labels(labels);

    dracostem_image *image = NULL;
    CHECK_STATUS(dracostem_image_from_buffer(labels, DRACOSTEM_SAMPLE_TYPE_U16, NX, NY, NZ, 0.25, 0.25, 0.5,
                                             NULL, &image),
                 DRACOSTEM_STATUS_OK);
    free(labels); /* the image holds a copy */
    dracostem_image_summary info;
    memset(&info, 0, sizeof info);
    CHECK_STATUS(dracostem_image_info(image, &info), DRACOSTEM_STATUS_OK);
    CHECK(info.shape[0] == NX && info.shape[1] == NY && info.shape[2] == NZ);
    CHECK(info.voxel_size[0] == 0.25 && info.voxel_size[2] == 0.5);
    CHECK(info.background == 1);
    CHECK(info.sample_type == DRACOSTEM_SAMPLE_TYPE_U16);
    CHECK(info.voxel_count == (uint64_t)NX * NY * NZ);
    CHECK(info.cell_count == 2);
    CHECK(strcmp(dracostem_image_last_error(image), "") == 0);

    /* A wrong handle type is detected. */
    CHECK_STATUS(dracostem_options_set_seed((dracostem_options *)(void *)image, 1), DRACOSTEM_STATUS_INVALID_HANDLE);
    CHECK_STATUS(dracostem_image_free(image), DRACOSTEM_STATUS_OK);
    /* A freed handle is detected. */
    CHECK_STATUS(dracostem_image_info(image, &info), DRACOSTEM_STATUS_INVALID_HANDLE);
}

static void test_image_errors(void) {
    dracostem_options *options = NULL;
    CHECK_STATUS(dracostem_options_new(&options), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_options_set_memory_limit(options, 1024), DRACOSTEM_STATUS_OK);
    uint8_t one = 2;
    dracostem_image *image = NULL;
    CHECK_STATUS(dracostem_image_from_buffer(&one, DRACOSTEM_SAMPLE_TYPE_U8, 64, 64, 64, 1, 1, 1, options, &image),
                 DRACOSTEM_STATUS_TOO_LARGE);
    CHECK(image == NULL);
    CHECK(strstr(dracostem_options_last_error(options), "64x64x64") != NULL);
    CHECK_STATUS(dracostem_image_from_buffer(&one, DRACOSTEM_SAMPLE_TYPE_U8, SIZE_MAX, SIZE_MAX, 2, 1, 1, 1,
                                             options, &image),
                 DRACOSTEM_STATUS_TOO_LARGE);
    CHECK_STATUS(dracostem_image_from_buffer(&one, 3, 1, 1, 1, 1, 1, 1, options, &image),
                 DRACOSTEM_STATUS_UNSUPPORTED_SAMPLE_TYPE);
    CHECK(image == NULL);
    CHECK_STATUS(dracostem_options_free(options), DRACOSTEM_STATUS_OK);
}

static void test_mesh_from_arrays(const char *out_dir) {
    const double vertices[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    const uint32_t triangles[12] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
    const uint32_t cells[8] = {2, 1, 2, 1, 2, 1, 2, 1};
    dracostem_mesh *mesh = NULL;
    CHECK_STATUS(dracostem_mesh_from_arrays(vertices, 4, triangles, cells, 4, 1, NULL, &mesh), DRACOSTEM_STATUS_OK);
    dracostem_mesh_summary info;
    CHECK_STATUS(dracostem_mesh_info(mesh, &info), DRACOSTEM_STATUS_OK);
    CHECK(info.vertex_count == 4 && info.triangle_count == 4 && info.cell_count == 1 && info.edge_count == 6);
    const double *xyz = NULL;
    size_t n = 0;
    CHECK_STATUS(dracostem_mesh_vertices(mesh, &xyz, &n), DRACOSTEM_STATUS_OK);
    CHECK(n == 4 && xyz != NULL && xyz[5] == 0.0 && xyz[11] == 1.0);
    const uint32_t *tris = NULL;
    CHECK_STATUS(dracostem_mesh_cell_triangles(mesh, 2, &tris, &n), DRACOSTEM_STATUS_OK);
    CHECK(n == 4);
    CHECK_STATUS(dracostem_mesh_check(mesh), DRACOSTEM_STATUS_OK);
    const uint32_t labels[1] = {2};
    const double volume[1] = {1.0 / 6.0};
    CHECK_STATUS(dracostem_mesh_set_cell_values(mesh, "volume", labels, volume, 1), DRACOSTEM_STATUS_OK);
    char path[4096];
    snprintf(path, sizeof path, "%s/capi_c_tetra.vtu", out_dir);
    CHECK_STATUS(dracostem_mesh_write(mesh, path, DRACOSTEM_MESH_FORMAT_FROM_EXTENSION), DRACOSTEM_STATUS_OK);
    FILE *f = fopen(path, "rb");
    CHECK(f != NULL);
    if (f) fclose(f);
    CHECK_STATUS(dracostem_mesh_write(mesh, "/nonexistent-dir/x.ply", DRACOSTEM_MESH_FORMAT_PLY), DRACOSTEM_STATUS_FILE_NOT_FOUND);
    CHECK(strstr(dracostem_mesh_last_error(mesh), "nonexistent-dir") != NULL);
    CHECK_STATUS(dracostem_mesh_free(mesh), DRACOSTEM_STATUS_OK);
}

/* ---- Pipeline steps: Delaunay + carving, DRACO optimization, dualization. ---- */

enum { BALL_N = 46, BALL_CELLS = 40 };

/* A ball of radius 20 voxels (0.5 µm) of Voronoi cells around pseudo-random seeds,
 * background 1 outside, cells 2.. */
static void fill_ball(uint16_t *labels) {
    double seeds[BALL_CELLS][3];
    uint32_t state = 12345u;
    int count = 0;
    while (count < BALL_CELLS) {
        double p[3];
        for (int a = 0; a < 3; a++) {
            state = state * 1664525u + 1013904223u;
            p[a] = ((double)(state >> 8) / 16777216.0 * 2.0 - 1.0) * 20.0;
        }
        if (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < 18.0 * 18.0) {
            for (int a = 0; a < 3; a++) seeds[count][a] = p[a];
            count++;
        }
    }
    for (int k = 0; k < BALL_N; k++)
        for (int j = 0; j < BALL_N; j++)
            for (int i = 0; i < BALL_N; i++) {
                double x[3] = {i - 23.0, j - 23.0, k - 23.0};
                uint16_t label = 1;
                if (x[0] * x[0] + x[1] * x[1] + x[2] * x[2] < 20.0 * 20.0) {
                    double best = 1e300;
                    for (int s = 0; s < BALL_CELLS; s++) {
                        double d = 0.0;
                        for (int a = 0; a < 3; a++) d += (x[a] - seeds[s][a]) * (x[a] - seeds[s][a]);
                        if (d < best) {
                            best = d;
                            label = (uint16_t)(s + 2);
                        }
                    }
                }
                labels[i + BALL_N * (j + BALL_N * k)] = label;
            }
}

static int count_reports(const char *step, double fraction, void *userdata) {
    (void)step;
    (void)fraction;
    (*(int *)userdata)++;
    return 1;
}

static int cancel_at_once(const char *step, double fraction, void *userdata) {
    (void)step;
    (void)fraction;
    (void)userdata;
    return 0;
}

static void test_pipeline_steps(void) {
    uint16_t *labels = malloc(sizeof(uint16_t) * BALL_N * BALL_N * BALL_N);
    CHECK(labels != NULL);
    if (!labels) return;
    fill_ball(labels);
    dracostem_image *image = NULL;
    CHECK_STATUS(dracostem_image_from_buffer(labels, DRACOSTEM_SAMPLE_TYPE_U16, BALL_N, BALL_N, BALL_N, 0.5, 0.5,
                                             0.5, NULL, &image),
                 DRACOSTEM_STATUS_OK);
    free(labels);
    dracostem_tissue *tissue = NULL;
    CHECK_STATUS(dracostem_tissue_new(image, NULL, NULL, NULL, &tissue), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_image_free(image), DRACOSTEM_STATUS_OK);

    dracostem_options *options = NULL;
    CHECK_STATUS(dracostem_options_new(&options), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_options_set(options, "seed", "5"), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_options_set(options, "optimize_cycles", "2"), DRACOSTEM_STATUS_OK);

    /* Step 1: the carved Delaunay complex. */
    dracostem_complex *complex = NULL;
    CHECK_STATUS(dracostem_tissue_delaunay(tissue, options, &complex), DRACOSTEM_STATUS_OK);
    dracostem_complex_summary info;
    memset(&info, 0, sizeof info);
    CHECK_STATUS(dracostem_complex_info(complex, &info), DRACOSTEM_STATUS_OK);
    CHECK(info.kind == DRACOSTEM_COMPLEX_KIND_DELAUNAY && info.optimize_runs == 0);
    CHECK(info.cell_count >= 30 && info.tetrahedron_count > info.cell_count);
    const uint32_t *tets = NULL;
    size_t tet_count = 0;
    CHECK_STATUS(dracostem_complex_tetrahedra(complex, &tets, &tet_count), DRACOSTEM_STATUS_OK);
    CHECK(tet_count == info.tetrahedron_count && tets != NULL);
    CHECK(tets != NULL && tets[0] < tets[1] && tets[1] < tets[2] && tets[2] < tets[3]);

    /* Step 2: DRACO; a cancelled run leaves the complex as it was. */
    CHECK_STATUS(dracostem_complex_optimize(complex, tissue, options, cancel_at_once, NULL),
                 DRACOSTEM_STATUS_CANCELLED);
    dracostem_complex_summary after;
    CHECK_STATUS(dracostem_complex_info(complex, &after), DRACOSTEM_STATUS_OK);
    CHECK(after.tetrahedron_count == info.tetrahedron_count && after.optimize_runs == 0);
    int reports = 0;
    CHECK_STATUS(dracostem_complex_optimize(complex, tissue, options, count_reports, &reports),
                 DRACOSTEM_STATUS_OK);
    CHECK(reports > 0);
    CHECK_STATUS(dracostem_complex_info(complex, &after), DRACOSTEM_STATUS_OK);
    CHECK(after.optimize_runs == 1 && after.optimize_steps > 0);
    CHECK(after.matched_corners_after >= after.matched_corners_before);

    /* Step 3: the dual mesh, the same as the one-call pipeline with the same options. */
    dracostem_mesh *stepped = NULL, *direct = NULL;
    CHECK_STATUS(dracostem_complex_dualize(complex, tissue, options, &stepped), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_mesh_check(stepped), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_options_set(options, "method", "draco"), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_tissue_mesh(tissue, options, NULL, NULL, &direct), DRACOSTEM_STATUS_OK);
    dracostem_mesh_summary a, b;
    CHECK_STATUS(dracostem_mesh_info(stepped, &a), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_mesh_info(direct, &b), DRACOSTEM_STATUS_OK);
    CHECK(a.vertex_count == b.vertex_count && a.triangle_count == b.triangle_count && a.cell_count == b.cell_count);

    /* Handle checks: wrong type, NULL, another tissue, free. */
    CHECK_STATUS(dracostem_complex_info((const dracostem_complex *)tissue, &info), DRACOSTEM_STATUS_INVALID_HANDLE);
    CHECK_STATUS(dracostem_complex_dualize(complex, NULL, NULL, &stepped), DRACOSTEM_STATUS_NULL_ARGUMENT);
    CHECK(strstr(dracostem_complex_last_error(complex), "tissue") != NULL);

    /* The layer complex (L1-L2 tetrahedra) and its dual. */
    dracostem_complex *layers = NULL;
    CHECK_STATUS(dracostem_tissue_layer_complex(tissue, NULL, &layers), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_complex_info(layers, &info), DRACOSTEM_STATUS_OK);
    CHECK(info.kind == DRACOSTEM_COMPLEX_KIND_LAYERS && info.tetrahedron_count > 0);
    dracostem_mesh *layer_mesh = NULL;
    CHECK_STATUS(dracostem_complex_dualize(layers, tissue, NULL, &layer_mesh), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_mesh_check(layer_mesh), DRACOSTEM_STATUS_OK);

    CHECK_STATUS(dracostem_mesh_free(layer_mesh), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_complex_free(layers), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_mesh_free(stepped), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_mesh_free(direct), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_complex_free(complex), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_complex_free(complex), DRACOSTEM_STATUS_INVALID_HANDLE);
    CHECK_STATUS(dracostem_complex_free(NULL), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_options_free(options), DRACOSTEM_STATUS_OK);
    CHECK_STATUS(dracostem_tissue_free(tissue), DRACOSTEM_STATUS_OK);
}

int main(int argc, char **argv) {
    const char *out_dir = argc > 1 ? argv[1] : ".";
    test_version_and_statuses();
    test_options();
    test_image_from_buffer();
    test_image_errors();
    test_mesh_from_arrays(out_dir);
    test_pipeline_steps();
    if (failures) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    printf("capi_c: all checks passed\n");
    return 0;
}
