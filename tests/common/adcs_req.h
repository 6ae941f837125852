/**
 * @file adcs_req.h
 * @brief Requirement tag of a CMocka test case: the requirement ids (docs/requirements.md) it verifies.
 *
 * Include after <cmocka.h>. tools/trace reads the tag from the test source; the test prints it as well, so
 * a run's log shows what each case verifies.
 */
#ifndef ADCS_REQ_H
#define ADCS_REQ_H

#define ADCS_REQUIREMENT(ids) print_message("[REQ] %s\n", ids)

#endif /* ADCS_REQ_H */
