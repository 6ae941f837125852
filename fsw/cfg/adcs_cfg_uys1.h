/**
 * @file adcs_cfg_uys1.h
 * @brief UYS-1 parameter table [001]: J = diag(0.1521, 0.1521, 0.0375) kg m^2 [3.1], three Sinclair
 *        RW-0.03 wheels on the body axes (2 mNm, 30 mNms, [Table 3.2]), FSW period 0.01 s [4.4],
 *        EKF Q, R [4.1, 4.2], PD k_p = 1, k_d = 2.5 [4.1], reference attitude identity, rate zero.
 */
#ifndef ADCS_CFG_UYS1_H
#define ADCS_CFG_UYS1_H

#include "adcs/adcs_fsw.h"

/** Fill p with the UYS-1 table: adcs_cfg_uys1_image converted by adcs_params_from_image (table entries only;
 *  the derived entries are filled at activation). Check with adcs_fsw_init. */
void adcs_cfg_uys1_fill(adcs_fsw_params_t *p);

#endif /* ADCS_CFG_UYS1_H */
