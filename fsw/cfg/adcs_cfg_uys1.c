/**
 * @file adcs_cfg_uys1.c
 * @brief UYS-1 parameter table [001]: the UYS-1 default image (fsw/table/adcs_cfg_uys1_image.c, values and
 *        their sources there) converted to this numeric variant.
 */
#include "adcs_cfg_uys1.h"

#include <stddef.h>

#include "adcs/adcs_params.h"

void adcs_cfg_uys1_fill(adcs_fsw_params_t *p)
{
    /* Function-static: keeps the image (1.3 KiB) off the caller's stack. Filled completely before each use,
     * so nothing is carried from one call to the next. */
    static adcs_table_image_t img;
    if (p != NULL) {
        adcs_cfg_uys1_image(&img);
        (void)adcs_params_from_image(&img, p, NULL); /* the default image passes its own range check */
    }
}
