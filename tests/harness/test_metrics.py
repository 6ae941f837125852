"""Metrics on synthetic signals with answers known in closed form."""

import math

import numpy as np
import pytest

from adcs_harness import metrics, quat

pytestmark = pytest.mark.req("HAR-02")


def test_settling_of_exponential_decay_matches_closed_form() -> None:
    # e = A exp(-t/tau) leaves the band b for the last time at t = tau ln(A/b).
    dt, tau, amp, band = 0.01, 7.0, 90.0, 0.5
    t = np.arange(0.0, 100.0, dt)
    e = amp * np.exp(-t / tau)
    expected = tau * math.log(amp / band)
    assert metrics.settling_time(t, e, band) == pytest.approx(expected, abs=dt)


def test_settling_uses_last_exit_and_per_axis_bands() -> None:
    t = np.arange(0.0, 10.0, 1.0)
    e = np.zeros((10, 2))
    e[2, 0] = 2.0  # inside the 3-deg band of axis 0
    e[6, 1] = 1.5  # outside the 1-deg band of axis 1 at t = 6: settles at t = 7
    assert metrics.settling_time(t, e, [3.0, 1.0]) == 7.0
    assert metrics.settling_time(t, e, [1.0, 1.0]) == 7.0
    e[9, 0] = 5.0
    assert metrics.settling_time(t, e, [3.0, 1.0]) == math.inf
    assert metrics.settling_time(t, np.zeros(10), 1.0) == 0.0


def test_settling_counts_nan_as_outside_and_validates() -> None:
    t = np.arange(5.0)
    e = np.array([0.0, np.nan, 0.0, 0.0, 0.0])
    assert metrics.settling_time(t, e, 1.0) == 2.0
    with pytest.raises(ValueError):
        metrics.settling_time(t, e, 0.0)
    with pytest.raises(ValueError):
        metrics.settling_time(t[:3], e, 1.0)


def test_band_of_sinusoid_is_its_amplitude() -> None:
    t = np.arange(0.0, 300.0, 0.01)
    e = np.column_stack([0.03 * np.sin(2 * np.pi * t / 7.0), 0.3 * np.cos(t)])
    band = metrics.band_max(t, e, 200.0, 300.0)
    assert band == pytest.approx([0.03, 0.3], rel=1e-4)
    with pytest.raises(ValueError):
        metrics.band_max(t, e, 400.0)


def test_error_angles_of_known_rotation() -> None:
    ang = np.radians(10.0)
    q = np.array([[math.sin(ang / 2), 0.0, 0.0, math.cos(ang / 2)], [0.0, 0.0, 0.0, -1.0]])
    assert quat.angle_deg(q) == pytest.approx([10.0, 0.0], abs=1e-12)
    # 2 q1 q4 = sin(angle): the small-angle vector of [001 3.10]
    assert quat.small_angle_deg(q)[0, 0] == pytest.approx(math.degrees(math.sin(ang)), rel=1e-12)


def test_wheel_power_and_time_fraction() -> None:
    tau = np.array([[1e-3, -2e-3, 0.0], [0.0, 0.0, 0.0]])
    w = np.array([[100.0, 50.0, 10.0], [1.0, 1.0, 1.0]])
    assert metrics.wheel_power_W(tau, w) == pytest.approx([0.2, 0.0])
    assert metrics.time_fraction([True, False, False, True]) == 0.5


def test_composition_convention_matches_dcm_product() -> None:
    # A(q (x) q') = A(q') A(q) [001 2.11], with A of [001 2.9].
    def dcm(q: np.ndarray) -> np.ndarray:
        q1, q2, q3, q4 = q
        return np.array([
            [q1**2 - q2**2 - q3**2 + q4**2, 2 * (q1 * q2 + q3 * q4), 2 * (q1 * q3 - q2 * q4)],
            [2 * (q1 * q2 - q3 * q4), -q1**2 + q2**2 - q3**2 + q4**2, 2 * (q2 * q3 + q1 * q4)],
            [2 * (q1 * q3 + q2 * q4), 2 * (q2 * q3 - q1 * q4), -q1**2 - q2**2 + q3**2 + q4**2]])
    q = np.array([0.1, -0.5, 0.3, 0.8]); q /= np.linalg.norm(q)
    qp = np.array([-0.7, 0.2, 0.4, 0.5]); qp /= np.linalg.norm(qp)
    assert np.allclose(dcm(quat.mul(q, qp)), dcm(qp) @ dcm(q), atol=1e-14)
    assert np.allclose(quat.error(q, q), [0, 0, 0, 1], atol=1e-15)
