/**
 * @file adcs_app_table.c
 * @brief fsw_table_t <-> table image, checks, activation and status (adcs_app_table.h).
 */
#include "adcs_app_table.h"

#include <limits.h>
#include <string.h>

#include "adcs/adcs_params.h"

/* One field copied between the message and the image: same name, same element type, same size (the message is
 * generated from the registry, so a mismatch is a build error here, not a silent misread). */
#define ADCS_AT_SIZE_OK(name, ...) \
    typedef char adcs_at_size_##name[(sizeof(((adcs_fsw_table_t *)0)->name) == sizeof(((adcs_table_image_t *)0)->name)) ? 1 : -1];
ADCS_TABLE_FIELDS(ADCS_AT_SIZE_OK)

#define ADCS_AT_TO_MSG(name, ...) (void)memcpy(&msg->name, img->name, sizeof img->name);
#define ADCS_AT_FROM_MSG(name, ...) (void)memcpy(img->name, &msg->name, sizeof img->name);

void adcs_app_table_to_msg(const adcs_table_image_t *img, int32_t version, int64_t utime, int64_t run_id,
                           adcs_fsw_table_t *msg)
{
    memset(msg, 0, sizeof *msg);
    msg->utime = utime;
    msg->run_id = run_id;
    msg->layout_version = ADCS_TABLE_LAYOUT_VERSION;
    msg->version = version;
    ADCS_TABLE_FIELDS(ADCS_AT_TO_MSG)
    msg->crc32 = adcs_app_u32_bits(adcs_table_image_crc(img));
}

adcs_status_t adcs_app_table_from_msg(const adcs_fsw_table_t *msg, adcs_table_image_t *img, adcs_table_id_t *id,
                                      adcs_table_diag_t *diag)
{
    adcs_table_diag_t d = {-1, -1, ADCS_TABLE_RULE_NONE, 0.0};
    memset(img, 0, sizeof *img);
    ADCS_TABLE_FIELDS(ADCS_AT_FROM_MSG)
    id->version = msg->version;
    id->crc = adcs_table_image_crc(img);
    if (msg->layout_version != ADCS_TABLE_LAYOUT_VERSION) {
        d.rule = ADCS_TABLE_RULE_LAYOUT;
        d.value = (double)msg->layout_version;
    } else if (id->crc != (uint32_t)msg->crc32) {
        d.rule = ADCS_TABLE_RULE_CRC;
        d.value = (double)(uint32_t)msg->crc32;
    }
    if (diag != NULL) { *diag = d; }
    return (d.rule == ADCS_TABLE_RULE_NONE) ? ADCS_OK : ADCS_E_PARAM;
}

adcs_app_drop_t adcs_app_decode_table(const void *data, size_t size, adcs_fsw_table_t *msg)
{
    const int n = ((size > 8U) && (size <= (size_t)INT_MAX)) ? adcs_fsw_table_t_decode(data, 0, (int)size, msg) : -1;
    return adcs_app_check_decode(data, size, __adcs_fsw_table_t_get_hash(), n);
}

adcs_app_drop_t adcs_app_decode_table_status(const void *data, size_t size, adcs_fsw_table_status_t *msg)
{
    const int n = ((size > 8U) && (size <= (size_t)INT_MAX)) ? adcs_fsw_table_status_t_decode(data, 0, (int)size, msg)
                                                             : -1;
    return adcs_app_check_decode(data, size, __adcs_fsw_table_status_t_get_hash(), n);
}

adcs_status_t adcs_app_table_activate(adcs_fsw_state_t *fsw, adcs_fsw_params_t *inactive,
                                      const adcs_table_image_t *img, const adcs_table_id_t *id,
                                      adcs_table_diag_t *diag)
{
    if (adcs_params_from_image(img, inactive, diag) != ADCS_OK) {
        /* refused before it reached the core's load: counted there all the same */
        return adcs_fsw_table_refuse(fsw, diag);
    }
    return adcs_fsw_table_load(fsw, inactive, id, diag);
}

void adcs_app_table_status(const adcs_fsw_table_t *msg, int8_t status_code, const adcs_table_diag_t *diag,
                           const adcs_fsw_state_t *fsw, adcs_fsw_table_status_t *st)
{
    memset(st, 0, sizeof *st);
    st->utime = msg->utime;
    st->run_id = msg->run_id;
    st->version = msg->version;
    st->crc32 = msg->crc32;
    st->status = status_code;
    st->field = (int16_t)((diag != NULL) ? diag->field : -1);
    st->element = (int16_t)((diag != NULL) ? diag->element : -1);
    st->rule = (int16_t)((diag != NULL) ? diag->rule : 0);
    st->value = (diag != NULL) ? diag->value : 0.0;
    st->active_version = fsw->tbl.id.version;
    st->active_crc32 = adcs_app_u32_bits(fsw->tbl.id.crc);
    st->load_count = fsw->tbl.load_count;
    st->reject_count = fsw->tbl.reject_count;
}
