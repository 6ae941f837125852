/**
 * @file adcs_app_opt.c
 * @brief Command-line numbers of the host programs (adcs_app_opt.h).
 */
#include "adcs_app_opt.h"

#include <stdlib.h>

int adcs_app_parse_real(const char *text, double lo, double hi, double *out)
{
    char *end = NULL;
    const double v = strtod(text, &end);
    /* !(v >= lo) and !(v <= hi) also refuse NaN; a finite [lo, hi] refuses the infinities */
    if ((end == text) || (*end != '\0') || !(v >= lo) || !(v <= hi)) { return -1; }
    *out = v;
    return 0;
}
