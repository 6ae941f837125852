/**
 * @file adcs_table_image.c
 * @brief The table image's field information (from the registry), range check and CRC-32 (adcs_table_image.h).
 *        Variant independent: one library (adcs_table) linked by every flight-core variant, the sim, the apps
 *        and the PIL image.
 */
#include "adcs/adcs_table_image.h"

#include <math.h>
#include <string.h>

#define ADCS_TI_INFO(name, member, kind, count, lo, hi, flags, ...) \
    {(uint16_t)offsetof(adcs_table_image_t, name), (uint8_t)(kind), (uint8_t)(count), (uint8_t)(flags), \
     (double)(lo), (double)(hi)},

const adcs_table_field_info_t adcs_table_field_info[ADCS_TABLE_N_FIELDS] = {ADCS_TABLE_FIELDS(ADCS_TI_INFO)};

/* The image must stay small enough for 16-bit offsets and 8-bit counts. */
/* cppcheck-suppress misra-c2012-2.3 ; compile-time check, docs/deviations.md */
typedef char adcs_table_image_size_ok[(sizeof(adcs_table_image_t) < 65536U) ? 1 : -1];

uint32_t adcs_crc32(uint32_t crc, const uint8_t *data, size_t n)
{
    /* CRC-32 one nibble at a time: 16 entries (64 B of constants) and two lookups per byte. Entry i is the CRC
     * register after shifting the 4-bit value i through the reflected polynomial 0xEDB88320. */
    static const uint32_t adcs_crc_nib[16] = {
        0x00000000U, 0x1DB71064U, 0x3B6E20C8U, 0x26D930ACU, 0x76DC4190U, 0x6B6B51F4U, 0x4DB26158U, 0x5005713CU,
        0xEDB88320U, 0xF00F9344U, 0xD6D6A3E8U, 0xCB61B38CU, 0x9B64C2B0U, 0x86D3D2D4U, 0xA00AE278U, 0xBDBDF21CU};
    uint32_t c = crc ^ 0xFFFFFFFFU;
    for (size_t i = 0U; i < n; ++i) {
        c ^= (uint32_t)data[i];
        c = (c >> 4) ^ adcs_crc_nib[c & 0x0FU];
        c = (c >> 4) ^ adcs_crc_nib[c & 0x0FU];
    }
    return c ^ 0xFFFFFFFFU;
}

/* Element size in the image. */
static size_t elem_size(uint8_t kind)
{
    size_t s = sizeof(double);
    if ((kind == (uint8_t)ADCS_TK_INT) || (kind == (uint8_t)ADCS_TK_BOOL) || (kind == (uint8_t)ADCS_TK_ENUM)) {
        s = sizeof(int32_t);
    } else if (kind == (uint8_t)ADCS_TK_TIME) {
        s = sizeof(int64_t);
    } else {
        /* double kinds */
    }
    return s;
}

/* Element e of field f as a double (integers exactly up to 2^53; the bounds of integer fields are below). */
static double elem_value(const adcs_table_image_t *img, const adcs_table_field_info_t *f, uint32_t e, uint64_t *bits)
{
    const uint8_t *base = (const uint8_t *)img;
    const uint8_t *p = &base[(size_t)f->offset + ((size_t)e * elem_size(f->kind))];
    double v;
    /* byte copies between uint8_t views of both objects (memcpy of compatible pointer types, MISRA 21.15) */
    if (elem_size(f->kind) == sizeof(int32_t)) {
        int32_t i;
        (void)memcpy((uint8_t *)&i, p, sizeof i);
        *bits = (uint64_t)(uint32_t)i;
        v = (double)i;
    } else if (f->kind == (uint8_t)ADCS_TK_TIME) {
        int64_t i;
        (void)memcpy((uint8_t *)&i, p, sizeof i);
        *bits = (uint64_t)i;
        v = (double)i;
    } else {
        (void)memcpy((uint8_t *)&v, p, sizeof v);
        (void)memcpy((uint8_t *)bits, (const uint8_t *)&v, sizeof v);
    }
    return v;
}

static int32_t elem_rule(const adcs_table_field_info_t *f, double v)
{
    int32_t rule = ADCS_TABLE_RULE_NONE;
    int lo_ok;
    if ((f->flags & (uint8_t)ADCS_TF_LO_OPEN) != 0U) {
        lo_ok = (v > f->lo) ? (int)1 : (int)0;
    } else {
        lo_ok = (v >= f->lo) ? (int)1 : (int)0;
    }
    if (isfinite(v) == 0) {
        rule = ADCS_TABLE_RULE_NONFINITE;
    } else if ((lo_ok == 0) || (v > f->hi)) {
        rule = ((f->kind == (uint8_t)ADCS_TK_BOOL) || (f->kind == (uint8_t)ADCS_TK_ENUM))
                   ? (int32_t)ADCS_TABLE_RULE_NOT_INTEGER
                   : (int32_t)ADCS_TABLE_RULE_BOUND;
    } else {
        /* in range */
    }
    return rule;
}

adcs_status_t adcs_table_image_check(const adcs_table_image_t *img, adcs_table_diag_t *diag)
{
    adcs_status_t st = ADCS_OK;
    adcs_table_diag_t d = {-1, -1, ADCS_TABLE_RULE_NONE, 0.0};
    if (img == NULL) {
        st = ADCS_E_NULL;
    }
    for (uint32_t i = 0U; (st == ADCS_OK) && (i < (uint32_t)ADCS_TABLE_N_FIELDS); ++i) {
        const adcs_table_field_info_t *f = &adcs_table_field_info[i];
        for (uint32_t e = 0U; (st == ADCS_OK) && (e < (uint32_t)f->count); ++e) {
            uint64_t bits;
            const double v = elem_value(img, f, e, &bits);
            const int32_t rule = elem_rule(f, v);
            if (rule != ADCS_TABLE_RULE_NONE) {
                d.field = (int32_t)i;
                d.element = (int32_t)e;
                d.rule = rule;
                d.value = v;
                st = ADCS_E_PARAM;
            }
        }
    }
    if (diag != NULL) {
        *diag = d;
    }
    return st;
}

uint32_t adcs_table_image_crc(const adcs_table_image_t *img)
{
    uint32_t crc = 0U;
    if (img == NULL) {
        return crc; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    for (uint32_t i = 0U; i < (uint32_t)ADCS_TABLE_N_FIELDS; ++i) {
        const adcs_table_field_info_t *f = &adcs_table_field_info[i];
        const size_t n = elem_size(f->kind);
        for (uint32_t e = 0U; e < (uint32_t)f->count; ++e) {
            uint64_t bits;
            uint8_t be[8];
            (void)elem_value(img, f, e, &bits);
            for (size_t b = 0U; b < n; ++b) { be[b] = (uint8_t)((bits >> (8U * (n - 1U - b))) & 0xFFU); }
            crc = adcs_crc32(crc, be, n);
        }
    }
    return crc;
}
