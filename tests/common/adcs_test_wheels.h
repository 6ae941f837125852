/**
 * @file adcs_test_wheels.h
 * @brief Arrange helper shared by the wheel-allocation tests.
 */
#ifndef ADCS_TEST_WHEELS_H
#define ADCS_TEST_WHEELS_H

#include "adcs_test.h"
#include "adcs/adcs_wheels.h"

/** A torque request u = (ux, uy, uz) [N m] to wheels at rest, all enabled. */
static inline adcs_wheels_in_t adcs_test_wheels_in(double ux, double uy, double uz)
{
    adcs_wheels_in_t in;
    in.torque_B.v[0] = adcs_r(ux);
    in.torque_B.v[1] = adcs_r(uy);
    in.torque_B.v[2] = adcs_r(uz);
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        in.h_Nms[j] = adcs_r(0.0);
        in.enabled[j] = 1;
    }
    return in;
}

#endif /* ADCS_TEST_WHEELS_H */
