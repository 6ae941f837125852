/**
 * @file adcs_app_opt.h
 * @brief Command-line numbers of the host programs (FSW node, PIL bridge): the whole argument, finite, within a
 *        range. atof takes "5x" as 5 and accepts "inf" and "nan"; this does not.
 */
#ifndef ADCS_APP_OPT_H
#define ADCS_APP_OPT_H

#ifdef __cplusplus
extern "C" {
#endif

/** *out = the number text spells, when all of text is one decimal number in [lo, hi] (finite); 0 on success,
 *  -1 otherwise (*out untouched). */
int adcs_app_parse_real(const char *text, double lo, double hi, double *out);

#ifdef __cplusplus
}
#endif

#endif /* ADCS_APP_OPT_H */
