/**
 * @file adcs_table_meta.c
 * @brief Names, units, scenario keys and messages of the FSW parameter table (adcs_table_meta.h).
 */
#include "adcs_table_meta.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define ADCS_TM_ENTRY(name, member, kind, count, lo, hi, flags, unit, key, xform, scale, enums, doc) \
    {#name, #member, unit, key, xform, (double)(scale), enums, doc},

const adcs_table_meta_t adcs_table_meta[ADCS_TABLE_N_FIELDS] = {ADCS_TABLE_FIELDS(ADCS_TM_ENTRY)};

static const char *const rule_names[ADCS_TABLE_N_RULES] = {
    "none", "nonfinite", "bound", "value", "representable", "inertia", "q_unit", "w_ref", "axis_unit",
    "axis_parallel", "span", "no_wheel", "h_meas", "gain_spd", "pid_ki", "rd_hysteresis", "fallback", "module",
    "layout", "crc"};

static const char *const rule_texts[ADCS_TABLE_N_RULES] = {
    "accepted",
    "not a finite number",
    "out of bound",
    "not one of the allowed values",
    "not representable in this numeric variant (overflow or a non-zero value that rounds to zero)",
    "inertia not symmetric positive definite (symmetry 1e-9 kg m^2, Cholesky pivots > 1e-9 kg m^2)",
    "reference quaternion not unit within 1e-6",
    "reference rate component above w_meas_max_rad_s",
    "wheel axis not unit within 1e-4",
    "two wheel axes parallel or anti-parallel (within 0.57 deg)",
    "the enabled wheels do not span 3 axes, which the selected 3-axis controller needs",
    "no wheel enabled, or a wheel enabled beyond n_wheels",
    "h_meas_max_Nms below a wheel's momentum limit",
    "robust gain matrix not symmetric positive definite",
    "robust PID k_i must be > 0 [001 3.21]",
    "rd_enter_rad_s must exceed rd_exit_rad_s",
    "st_fallback_us below st_outage_us",
    "refused by a module's own validation of the derived table",
    "table of another layout version",
    "CRC-32 does not match the table content"};

int adcs_table_find_name(const char *name)
{
    for (int i = 0; (name != NULL) && (i < (int)ADCS_TABLE_N_FIELDS); ++i) {
        if (strcmp(adcs_table_meta[i].name, name) == 0) { return i; }
    }
    return -1;
}

int adcs_table_find_key(const char *key)
{
    for (int i = 0; (key != NULL) && (key[0] != '\0') && (i < (int)ADCS_TABLE_N_FIELDS); ++i) {
        if (strcmp(adcs_table_meta[i].key, key) == 0) { return i; }
    }
    return -1;
}

const char *adcs_table_rule_name(int32_t rule)
{
    return (rule >= 0 && rule < ADCS_TABLE_N_RULES) ? rule_names[rule] : "unknown";
}

const char *adcs_table_rule_text(int32_t rule)
{
    return (rule >= 0 && rule < ADCS_TABLE_N_RULES) ? rule_texts[rule] : "unknown rule";
}

/* Copy the k-th '|'-separated value of enums (with its ','-separated aliases) into buf. */
static const char *enum_slot(const char *enums, int k, char *buf, size_t n)
{
    const char *p = enums;
    for (int i = 0; i < k && p != NULL; ++i) {
        p = strchr(p, '|');
        if (p != NULL) { ++p; }
    }
    if (p == NULL || n == 0U) { return NULL; }
    const char *end = strchr(p, '|');
    size_t len = (end != NULL) ? (size_t)(end - p) : strlen(p);
    if (len >= n) { len = n - 1U; }
    memcpy(buf, p, len);
    buf[len] = '\0';
    return buf;
}

int adcs_table_enum_value(int field, const char *name, int32_t *value)
{
    if (field < 0 || field >= (int)ADCS_TABLE_N_FIELDS || name == NULL || value == NULL) { return -1; }
    const adcs_table_field_info_t *f = &adcs_table_field_info[field];
    if (f->kind == ADCS_TK_BOOL) {
        if (strcmp(name, "true") == 0) { *value = 1; return 0; }
        if (strcmp(name, "false") == 0) { *value = 0; return 0; }
        return -1;
    }
    const char *enums = adcs_table_meta[field].enums;
    if (f->kind != ADCS_TK_ENUM || enums[0] == '\0') { return -1; }
    for (int k = 0; k <= (int)(f->hi - f->lo); ++k) {
        char slot[96];
        if (enum_slot(enums, k, slot, sizeof slot) == NULL) { return -1; }
        for (char *a = slot; a != NULL;) { /* aliases of value k, ','-separated */
            char *comma = strchr(a, ',');
            if (comma != NULL) { *comma = '\0'; }
            if (strcmp(a, name) == 0) {
                *value = (int32_t)f->lo + k;
                return 0;
            }
            a = (comma != NULL) ? (comma + 1) : NULL;
        }
    }
    return -1;
}

const char *adcs_table_enum_name(int field, int32_t v, char *buf, size_t n)
{
    if (n == 0U) { return buf; }
    buf[0] = '\0';
    if (field < 0 || field >= (int)ADCS_TABLE_N_FIELDS) { return buf; }
    const adcs_table_field_info_t *f = &adcs_table_field_info[field];
    if (f->kind == ADCS_TK_BOOL) {
        (void)snprintf(buf, n, "%s", (v != 0) ? "true" : "false");
        return buf;
    }
    if (f->kind != ADCS_TK_ENUM || v < (int32_t)f->lo || v > (int32_t)f->hi) { return buf; }
    char slot[96];
    if (enum_slot(adcs_table_meta[field].enums, (int)(v - (int32_t)f->lo), slot, sizeof slot) != NULL) {
        char *comma = strchr(slot, ',');
        if (comma != NULL) { *comma = '\0'; }
        (void)snprintf(buf, n, "%s", slot);
    }
    return buf;
}

const char *adcs_table_enum_list(int field, char *buf, size_t n)
{
    if (n == 0U) { return buf; }
    buf[0] = '\0';
    if (field < 0 || field >= (int)ADCS_TABLE_N_FIELDS) { return buf; }
    const adcs_table_field_info_t *f = &adcs_table_field_info[field];
    if (f->kind == ADCS_TK_BOOL) {
        (void)snprintf(buf, n, "true, false");
        return buf;
    }
    size_t used = 0U;
    for (const char *p = adcs_table_meta[field].enums; *p != '\0' && used + 3U < n; ++p) {
        if (*p == '|' || *p == ',') {
            buf[used++] = ',';
            buf[used++] = ' ';
        } else {
            buf[used++] = *p;
        }
    }
    buf[used] = '\0';
    return buf;
}

static size_t elem_size(uint8_t kind)
{
    if (kind == ADCS_TK_INT || kind == ADCS_TK_BOOL || kind == ADCS_TK_ENUM) { return sizeof(int32_t); }
    return (kind == ADCS_TK_TIME) ? sizeof(int64_t) : sizeof(double);
}

double adcs_table_get(const adcs_table_image_t *img, int f, int e)
{
    const adcs_table_field_info_t *fi = &adcs_table_field_info[f];
    const unsigned char *p = (const unsigned char *)img + fi->offset + (size_t)e * elem_size(fi->kind);
    if (elem_size(fi->kind) == sizeof(int32_t)) {
        int32_t v;
        memcpy(&v, p, sizeof v);
        return (double)v;
    }
    if (fi->kind == ADCS_TK_TIME) {
        int64_t v;
        memcpy(&v, p, sizeof v);
        return (double)v;
    }
    double v;
    memcpy(&v, p, sizeof v);
    return v;
}

void adcs_table_set(adcs_table_image_t *img, int f, int e, double v)
{
    const adcs_table_field_info_t *fi = &adcs_table_field_info[f];
    unsigned char *p = (unsigned char *)img + fi->offset + (size_t)e * elem_size(fi->kind);
    if (elem_size(fi->kind) == sizeof(int32_t)) {
        const int32_t i = (int32_t)v;
        memcpy(p, &i, sizeof i);
    } else if (fi->kind == ADCS_TK_TIME) {
        const int64_t i = (int64_t)v;
        memcpy(p, &i, sizeof i);
    } else {
        memcpy(p, &v, sizeof v);
    }
}

/* A double as a TOML float that reads back to the same bits. */
static void fmt_real(char *buf, size_t n, double v)
{
    for (int prec = 15; prec <= 17; ++prec) { /* shortest of %.15g .. %.17g that reads back exactly */
        (void)snprintf(buf, n, "%.*g", prec, v);
        if (strtod(buf, NULL) == v) { break; }
    }
    if (strpbrk(buf, ".eEn") == NULL) { (void)strncat(buf, ".0", n - strlen(buf) - 1U); }
}

static void fmt_elem(char *buf, size_t n, const adcs_table_image_t *img, int f, int e)
{
    const adcs_table_field_info_t *fi = &adcs_table_field_info[f];
    const double v = adcs_table_get(img, f, e);
    if (fi->kind == ADCS_TK_BOOL || (fi->kind == ADCS_TK_ENUM && adcs_table_meta[f].enums[0] != '\0')) {
        char name[64];
        (void)snprintf(buf, n, "\"%s\"", adcs_table_enum_name(f, (int32_t)v, name, sizeof name));
        if (fi->kind == ADCS_TK_BOOL) { (void)snprintf(buf, n, "%s", name); }
    } else if (fi->kind == ADCS_TK_INT || fi->kind == ADCS_TK_ENUM || fi->kind == ADCS_TK_TIME) {
        (void)snprintf(buf, n, "%.0f", v);
    } else {
        fmt_real(buf, n, v);
    }
}

const char *adcs_table_diag_format(const adcs_table_diag_t *d, char *buf, size_t n)
{
    if (n == 0U) { return buf; }
    if (d == NULL || d->rule == ADCS_TABLE_RULE_NONE) {
        (void)snprintf(buf, n, "accepted");
        return buf;
    }
    if (d->field < 0 || d->field >= (int32_t)ADCS_TABLE_N_FIELDS) {
        (void)snprintf(buf, n, "%s", adcs_table_rule_text(d->rule));
        return buf;
    }
    const adcs_table_meta_t *m = &adcs_table_meta[d->field];
    const adcs_table_field_info_t *fi = &adcs_table_field_info[d->field];
    char where[128];
    if (m->key[0] != '\0') {
        (void)snprintf(where, sizeof where, "%s (fsw.%s)", m->name, m->key);
    } else {
        (void)snprintf(where, sizeof where, "%s", m->name);
    }
    char elem[24] = "";
    if (fi->count > 1U && d->element >= 0) { (void)snprintf(elem, sizeof elem, "[%d]", (int)d->element); }
    char val[40];
    fmt_real(val, sizeof val, d->value);
    if (d->rule == ADCS_TABLE_RULE_BOUND) {
        char lo[40];
        char hi[40];
        (void)snprintf(lo, sizeof lo, "%.9g", fi->lo);
        (void)snprintf(hi, sizeof hi, "%.9g", fi->hi);
        (void)snprintf(buf, n, "%s%s = %s %s: out of bound %s%s, %s] %s", where, elem, val, m->unit,
                       ((fi->flags & ADCS_TF_LO_OPEN) != 0U) ? "(" : "[", lo, hi, m->unit);
    } else if (d->rule == ADCS_TABLE_RULE_NOT_INTEGER) {
        char list[160];
        (void)snprintf(buf, n, "%s%s = %s: %s (%s)", where, elem, val, adcs_table_rule_text(d->rule),
                       adcs_table_enum_list(d->field, list, sizeof list));
    } else {
        (void)snprintf(buf, n, "%s%s = %s %s: %s", where, elem, val, m->unit, adcs_table_rule_text(d->rule));
    }
    return buf;
}

/* Rows of a matrix-shaped field when written (J_B, gain matrices: 3; wheel axes: n of 3). */
static int row_len(int f)
{
    const unsigned c = adcs_table_field_info[f].count;
    return (c == 9U || c == 12U) ? 3 : (int)c;
}

int adcs_table_write_toml(FILE *f, const adcs_table_image_t *img, const adcs_table_id_t *id)
{
    if (f == NULL || img == NULL) { return -1; }
    int rc = 0;
    rc |= (fprintf(f, "# FSW parameter table (docs/tables.md): stored units, registry order\n") < 0);
    rc |= (fprintf(f, "[id]\nlayout_version = %d\n", ADCS_TABLE_LAYOUT_VERSION) < 0);
    if (id != NULL) {
        rc |= (fprintf(f, "version = %d\ncrc32 = \"0x%08x\"\n", (int)id->version, (unsigned)id->crc) < 0);
    }
    rc |= (fprintf(f, "\n[table]\n") < 0);
    for (int i = 0; i < (int)ADCS_TABLE_N_FIELDS; ++i) {
        const adcs_table_meta_t *m = &adcs_table_meta[i];
        const int count = (int)adcs_table_field_info[i].count;
        const int rl = row_len(i);
        char v[64];
        rc |= (fprintf(f, "%s = ", m->name) < 0);
        if (count == 1) {
            fmt_elem(v, sizeof v, img, i, 0);
            rc |= (fputs(v, f) < 0);
        } else {
            rc |= (fputs("[", f) < 0);
            for (int e = 0; e < count; ++e) {
                if (rl < count && e % rl == 0) { rc |= (fputs((e == 0) ? "[" : ", [", f) < 0); }
                else if (e > 0) { rc |= (fputs(", ", f) < 0); }
                fmt_elem(v, sizeof v, img, i, e);
                rc |= (fputs(v, f) < 0);
                if (rl < count && e % rl == rl - 1) { rc |= (fputs("]", f) < 0); }
            }
            rc |= (fputs("]", f) < 0);
        }
        rc |= (fprintf(f, "  # [%s]%s%s\n", m->unit, (m->key[0] != '\0') ? " fsw." : "", m->key) < 0);
    }
    return (rc != 0 || ferror(f)) ? -1 : 0;
}
