/* Builds a two-cell image through the installed library and prints its version and cells. */
#include <dracostem.h>

#include <stdint.h>
#include <stdio.h>

int main(void) {
    uint8_t labels[2 * 2 * 2] = {1, 2, 1, 2, 1, 3, 1, 3};
    dracostem_image *image = NULL;
    dracostem_status status = dracostem_image_from_buffer(labels, DRACOSTEM_SAMPLE_TYPE_U8, 2, 2, 2, 1.0, 1.0,
                                                          1.0, NULL, &image);
    if (status != DRACOSTEM_STATUS_OK) {
        fprintf(stderr, "consumer: %s\n", dracostem_status_str(status));
        return 1;
    }
    dracostem_image_summary info;
    if (dracostem_image_info(image, &info) != DRACOSTEM_STATUS_OK) return 1;
    printf("consumer: dracostem %s, %llu cells\n", dracostem_version(), (unsigned long long)info.cell_count);
    dracostem_image_free(image);
    return 0;
}
