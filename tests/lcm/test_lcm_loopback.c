/**
 * @file test_lcm_loopback.c
 * @brief LCM UDP multicast works on this machine's loopback: a wheel command published on a private URL
 *        (own port, ttl=0) is received intact. Run through tools/netns-run (own network namespace).
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "adcs_req.h"
#include <lcm/lcm.h>
#include "adcs_wheel_cmd_t.h"

static const char *g_url = NULL;

typedef struct {
    int received;
    adcs_wheel_cmd_t msg;
} rx_t;

static void on_cmd(const lcm_recv_buf_t *rbuf, const char *channel, const adcs_wheel_cmd_t *msg, void *user)
{
    (void)rbuf;
    (void)channel;
    rx_t *rx = (rx_t *)user;
    rx->msg = *msg;
    rx->received++;
}

static void test_publish_receive(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("LCM-02");
    lcm_t *lcm = lcm_create(g_url);
    assert_non_null(lcm);
    rx_t rx;
    memset(&rx, 0, sizeof rx);
    adcs_wheel_cmd_t_subscription_t *sub = adcs_wheel_cmd_t_subscribe(lcm, "ADCS_WHEEL_CMD", on_cmd, &rx);
    assert_non_null(sub);
    adcs_wheel_cmd_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.utime = 5000;
    cmd.step = 7;
    cmd.n_wheels = 3;
    cmd.torque_Nm[1] = -1.25e-3;
    cmd.enabled[0] = cmd.enabled[1] = cmd.enabled[2] = 1;
    /* UDP may drop: re-publish until received, bounded (10 tries, 200 ms each). */
    for (int attempt = 0; attempt < 10 && rx.received == 0; ++attempt) {
        assert_int_equal(adcs_wheel_cmd_t_publish(lcm, "ADCS_WHEEL_CMD", &cmd), 0);
        (void)lcm_handle_timeout(lcm, 200);
    }
    assert_true(rx.received >= 1);
    assert_int_equal(rx.msg.step, 7);
    assert_memory_equal(rx.msg.torque_Nm, cmd.torque_Nm, sizeof cmd.torque_Nm);
    adcs_wheel_cmd_t_unsubscribe(lcm, sub);
    lcm_destroy(lcm);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s LCM_URL\n", argv[0]);
        return 2;
    }
    g_url = argv[1];
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_publish_receive)};
    return cmocka_run_group_tests_name("lcm_loopback", tests, NULL, NULL);
}
