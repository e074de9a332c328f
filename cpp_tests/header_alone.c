/* The header compiles alone as C11 (-Wall -Wextra -Wpedantic -Werror) and its version
 * macros agree with the loaded library. */
#include "dracostem.h"

#include <stdio.h>
#include <string.h>

int main(void) {
    if (strcmp(dracostem_version(), DRACOSTEM_VERSION_STRING) != 0 ||
        dracostem_version_number() != DRACOSTEM_VERSION_NUMBER) {
        fprintf(stderr, "header %s but library %s\n", DRACOSTEM_VERSION_STRING, dracostem_version());
        return 1;
    }
    return 0;
}
