/**
 * @file adcs_status.h
 * @brief Status codes returned by every flight-core function that can fail.
 */
#ifndef ADCS_STATUS_H
#define ADCS_STATUS_H

typedef enum {
    ADCS_OK = 0,          /**< success */
    ADCS_E_NULL = 1,      /**< a required pointer argument was NULL */
    ADCS_E_PARAM = 2,     /**< a parameter table entry is out of range or not finite */
    ADCS_E_INPUT = 3,     /**< an input was rejected (the output is still safe) */
    ADCS_E_STATE = 4,     /**< the module was not initialised or its state is invalid */
    ADCS_E_NUMERIC = 5    /**< a numeric guard tripped (degenerate norm, singular matrix) */
} adcs_status_t;

#endif /* ADCS_STATUS_H */
