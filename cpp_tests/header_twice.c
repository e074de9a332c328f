/* The header included twice in one translation unit (include guard). */
#include "dracostem.h"
#include "dracostem.h"

int main(void) {
    dracostem_status status = DRACOSTEM_STATUS_OK;
    return dracostem_status_str(status)[0] == 's' ? 0 : 1;
}
