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

int main(int argc, char **argv) {
    const char *out_dir = argc > 1 ? argv[1] : ".";
    test_version_and_statuses();
    test_options();
    test_image_from_buffer();
    test_image_errors();
    test_mesh_from_arrays(out_dir);
    if (failures) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    printf("capi_c: all checks passed\n");
    return 0;
}
