"""adcs_harness.mc.dists: every distribution's parameters checked, its samples' moments and bounds.

Statistical tolerances: N draws from a fixed seed (the tests are deterministic); a mean is asserted within 5
standard errors, a standard deviation within 5 of its standard errors (sigma / sqrt(2 N) for a normal), a
frequency within 5 binomial standard errors, and a distribution against its CDF by a Kolmogorov-Smirnov
test at p > 1e-3: with a fresh seed a correct sampler would fail one of these less than once in a thousand.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy import stats as sps

from adcs_harness import quat
from adcs_harness.mc import dists

pytestmark = pytest.mark.req("MC-12")

N = 4000
SE = 5.0           # standard errors allowed on a mean, a sigma, a frequency
KS_P = 1e-3        # smallest accepted KS p-value


def draws(dist: dists.Distribution, nominal: Any, params: dict[str, Any], n: int = N, seed: int = 1) -> np.ndarray:
    dist.validate(params, nominal)
    rng = np.random.default_rng(seed)
    return np.array([dist.sample(rng, nominal, params) for _ in range(n)], dtype=float)


def assert_mean_std(x: np.ndarray, mean: Any, std: Any) -> None:
    mean, std = np.broadcast_to(mean, x.shape[1:]), np.broadcast_to(std, x.shape[1:])
    n = x.shape[0]
    assert np.all(np.abs(x.mean(axis=0) - mean) <= SE * std / math.sqrt(n)), (x.mean(axis=0), mean)
    assert np.all(np.abs(x.std(axis=0, ddof=1) - std) <= SE * std / math.sqrt(2 * n)), (x.std(axis=0), std)


def angle_between_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    c = np.einsum("ij,ij->i", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


# --- normal ---------------------------------------------------------------------------------------


def test_normal_scalar_and_elementwise_moments() -> None:
    x = draws(dists.NORMAL, 2.5, {"sigma": 0.1})
    assert_mean_std(x, 2.5, 0.1)
    # rel_sigma is relative to |nominal| element by element (a zero element stays exactly the nominal)
    v = draws(dists.NORMAL, [0.0, -2.0, 10.0], {"rel_sigma": 0.05})
    assert np.all(v[:, 0] == 0.0)
    assert_mean_std(v[:, 1:], [-2.0, 10.0], [0.1, 0.5])
    # sigma per element, and an explicit mean
    w = draws(dists.NORMAL, [1.0, 1.0], {"sigma": [0.1, 0.3], "mean": [5.0, -5.0]})
    assert_mean_std(w, [5.0, -5.0], [0.1, 0.3])


def test_normal_truncated_by_bounds_and_by_sigma() -> None:
    lo, hi = 2.45, 2.7
    x = draws(dists.NORMAL, 2.5, {"sigma": 0.1, "truncate": [lo, hi]})
    assert x.min() >= lo and x.max() <= hi
    a, b = (lo - 2.5) / 0.1, (hi - 2.5) / 0.1
    m, var = sps.truncnorm.stats(a, b, loc=2.5, scale=0.1, moments="mv")
    assert_mean_std(x, float(m), math.sqrt(float(var)))
    assert sps.kstest(x, sps.truncnorm(a, b, loc=2.5, scale=0.1).cdf).pvalue > KS_P

    y = draws(dists.NORMAL, [1.0, -3.0, 0.0], {"sigma": [0.5, 0.2, 1.0], "truncate_sigma": 1.5})
    assert np.all(np.abs(y - [1.0, -3.0, 0.0]) <= 1.5 * np.array([0.5, 0.2, 1.0]))
    # a bound far in the tail, and a one-sided bound: inversion, no rejection loop, bounds never crossed
    z = draws(dists.NORMAL, 0.0, {"sigma": 1.0, "truncate": [6.0, 6.5]}, n=500)
    assert z.min() >= 6.0 and z.max() <= 6.5
    pos = draws(dists.NORMAL, 0.1, {"sigma": 1.0, "truncate": [0.0, math.inf]})
    assert pos.min() >= 0.0
    assert abs(pos.mean() - float(sps.truncnorm.mean(-0.1, math.inf, loc=0.1))) < SE / math.sqrt(N)


def test_normal_sigma_zero_is_the_nominal_and_output_is_float() -> None:
    rng = np.random.default_rng(0)
    assert dists.NORMAL.sample(rng, 3, {"sigma": 0.0}) == 3.0
    v = dists.NORMAL.sample(rng, [[1, 2], [3, 4]], {"sigma": 0.1})
    assert isinstance(v, list) and all(isinstance(e, float) for row in v for e in row)


@pytest.mark.parametrize("params, nominal, message", [
    ({"sigma": -0.1}, 1.0, "sigma must be >= 0"),
    ({"rel_sigma": 0.1, "sigma": 0.1}, 1.0, "exactly one of sigma or rel_sigma"),
    ({}, 1.0, "exactly one of sigma or rel_sigma"),
    ({"sigma": 0.1, "truncate": [2.0, 1.0]}, 1.0, "lo < hi"),
    ({"sigma": 0.1, "truncate": [1.0]}, 1.0, "truncate must be [lo, hi]"),
    ({"sigma": 0.1, "truncate": [0.0, 2.0], "truncate_sigma": 2}, 1.0, "at most one of truncate or truncate_sigma"),
    ({"sigma": 0.1, "truncate_sigma": 0}, 1.0, "truncate_sigma must be > 0"),
    ({"sigma": [0.1, 0.2]}, [1.0, 2.0, 3.0], "sigma must be a number or an array of shape [3]"),
    ({"sigma": 0.1, "spread": 2}, 1.0, "unknown parameter spread"),
    ({"sigma": 0.1}, "mekf", "the nominal is a string"),
    ({"sigma": 0.1}, None, "give mean"),
    ({"sigma": 0.0, "truncate": [2.0, 3.0]}, 1.0, "sigma 0 has its mean outside"),
])
def test_normal_refuses(params: dict[str, Any], nominal: Any, message: str) -> None:
    with pytest.raises(ValueError, match="^normal: ") as exc:
        dists.NORMAL.validate(params, nominal)
    assert message in str(exc.value)


# --- inertia ------------------------------------------------------------------------------------


PYRAMID_J = [[0.30, 0.004, -0.002], [0.004, 0.25, 0.003], [-0.002, 0.003, 0.12]]
UYS1_J = [0.1521, 0.1521, 0.0375]


def test_inertia_dispersion_is_symmetric_positive_definite_and_physical() -> None:
    inertia = dists.get("normal", "spacecraft.inertia_kg_m2")
    assert inertia is dists.INERTIA_NORMAL
    params = {"rel_sigma": 0.3, "axes_sigma_deg": 10.0}  # large: many draws need the triangle resample
    inertia.validate(params, PYRAMID_J)
    rng = np.random.default_rng(5)
    l0 = np.linalg.eigvalsh(np.array(PYRAMID_J))
    for _ in range(2000):
        J = inertia.sample(rng, PYRAMID_J, params)
        assert isinstance(J, list) and len(J) == 3 and all(isinstance(r, list) and len(r) == 3 for r in J)
        assert all(J[i][j] == J[j][i] for i in range(3) for j in range(3))  # exactly symmetric
        l = np.linalg.eigvalsh(np.array(J))
        assert l[0] > 0 and l[2] <= l[0] + l[1]
        assert np.all(np.abs(l - l0) <= 3 * 0.3 * l0 * (1 + 1e-9))  # z truncated at 3 sigma


def test_inertia_moments_dispersed_as_stated_and_diagonal_stays_diagonal() -> None:
    x = draws(dists.INERTIA_NORMAL, UYS1_J, {"rel_sigma": 0.05})
    assert np.all(x[:, [0, 0, 1, 1, 2, 2], [1, 2, 0, 2, 0, 1]] == 0.0)  # V = I kept: no products of inertia
    sd = 0.05 * np.array(UYS1_J) * math.sqrt(float(sps.truncnorm.var(-3, 3)))
    assert_mean_std(x[:, [0, 1, 2], [0, 1, 2]], UYS1_J, sd)
    # absolute sigma, and the principal axes turned by a small rotation
    y = draws(dists.INERTIA_NORMAL, PYRAMID_J, {"sigma": 0.002, "axes_sigma_deg": 2.0}, n=1000)
    l0, V0 = np.linalg.eigh(np.array(PYRAMID_J))
    ls, Vs = np.linalg.eigh(y)
    assert np.all(np.abs(ls - l0) <= 3 * 0.002 + 1e-12)
    tilt = np.degrees(np.arccos(np.clip(np.abs(np.einsum("ij,nij->nj", V0, Vs)), 0, 1)))
    assert 0.5 < float(np.median(tilt)) < 5.0 and float(tilt.max()) < 15.0


def test_inertia_refuses_values_that_can_make_a_moment_non_positive() -> None:
    with pytest.raises(ValueError, match="rel_sigma must be < 1/3"):
        dists.INERTIA_NORMAL.validate({"rel_sigma": 1 / 3}, UYS1_J)
    with pytest.raises(ValueError, match=r"sigma must be < the smallest principal moment / 3 = 0.0125"):
        dists.INERTIA_NORMAL.validate({"sigma": 0.0125}, UYS1_J)
    with pytest.raises(ValueError, match="not symmetric"):
        dists.INERTIA_NORMAL.validate({"sigma": 0.001}, [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match="triangle inequality"):
        dists.INERTIA_NORMAL.validate({"sigma": 0.001}, [0.0863, 0.5140, 0.7663])
    with pytest.raises(ValueError, match="3 numbers .diagonal. or a 3x3 array"):
        dists.INERTIA_NORMAL.validate({"sigma": 0.001}, [1.0, 1.0])
    with pytest.raises(ValueError, match="unknown parameter truncate"):
        dists.INERTIA_NORMAL.validate({"sigma": 0.001, "truncate": [0, 1]}, UYS1_J)


class _AlwaysFlat:
    """A stand-in Generator whose uniforms make a plate's moments (1, 1, 2) violate the triangle inequality."""

    def __init__(self) -> None:
        self.calls = 0

    def random(self, size: int) -> np.ndarray:
        self.calls += 1
        return np.array([0.01, 0.01, 0.99])


def test_inertia_gives_up_after_100_draws_with_a_clear_error() -> None:
    rng = _AlwaysFlat()
    with pytest.raises(ValueError, match="no physical inertia in 100 draws .*triangle inequality.*reduce sigma"):
        dists.INERTIA_NORMAL.sample(rng, [1.0, 1.0, 2.0], {"rel_sigma": 0.1})  # type: ignore[arg-type]
    assert rng.calls == 100


# --- uniform, choice ------------------------------------------------------------------------------


def test_uniform_bounds_and_moments_scalar_and_elementwise() -> None:
    x = draws(dists.DISTRIBUTIONS["uniform"], 2.0e-3, {"low": 1.6e-3, "high": 2.0e-3})
    assert x.min() >= 1.6e-3 and x.max() <= 2.0e-3
    assert_mean_std(x, 1.8e-3, 0.4e-3 / math.sqrt(12))
    assert sps.kstest(x, sps.uniform(1.6e-3, 0.4e-3).cdf).pvalue > KS_P
    v = draws(dists.DISTRIBUTIONS["uniform"], [0.0, 2.0, 0.0], {"low": [-1.0, 1.0, 5.0], "high": [1.0, 3.0, 5.0]})
    assert np.all(v >= [-1.0, 1.0, 5.0]) and np.all(v <= [1.0, 3.0, 5.0]) and np.all(v[:, 2] == 5.0)
    s = draws(dists.DISTRIBUTIONS["uniform"], [0.0, 2.0, 0.0], {"low": -1.0, "high": 1.0})  # scalar bounds
    assert s.shape == (N, 3) and s.min() >= -1 and s.max() <= 1


@pytest.mark.parametrize("params, nominal, message", [
    ({"low": 2.0, "high": 1.0}, 1.0, "low must be <= high"),
    ({"low": 1.0}, 1.0, "missing parameter high"),
    ({"low": [0.0, 0.0], "high": 1.0}, [1.0, 2.0, 3.0], "low must be a number or an array of shape [3]"),
    ({"low": 0.0, "high": 1.0}, "x", "the nominal is a string"),
    ({"low": 0.0, "high": math.inf}, 1.0, "high must be finite"),
])
def test_uniform_refuses(params: dict[str, Any], nominal: Any, message: str) -> None:
    with pytest.raises(ValueError) as exc:
        dists.DISTRIBUTIONS["uniform"].validate(params, nominal)
    assert message in str(exc.value) and str(exc.value).startswith("uniform: ")


def test_choice_frequencies_follow_the_weights() -> None:
    choice = dists.DISTRIBUTIONS["choice"]
    params = {"values": [1.0, 2.0, 4.0, 8.0], "weights": [1.0, 2.0, 0.0, 1.0]}
    choice.validate(params, 2.0)
    rng = np.random.default_rng(3)
    x = np.array([choice.sample(rng, 2.0, params) for _ in range(N)])
    p = np.array([0.25, 0.5, 0.0, 0.25])
    freq = np.array([(x == v).mean() for v in params["values"]])
    assert freq[2] == 0.0  # a zero weight is never drawn
    assert np.all(np.abs(freq - p) <= SE * np.sqrt(p * (1 - p) / N))
    unweighted = [choice.sample(rng, "mekf", {"values": ["ekf", "mekf"]}) for _ in range(N)]
    assert abs(unweighted.count("ekf") / N - 0.5) <= SE * 0.5 / math.sqrt(N)
    # arrays are returned as copies: a sample cannot alter the parameters
    vec = {"values": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]}
    got = choice.sample(rng, [1.0, 0.0, 0.0], vec)
    got[0] = 99.0
    assert vec["values"] == [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]


@pytest.mark.parametrize("params, nominal, message", [
    ({"values": []}, 1.0, "values must be a non-empty array"),
    ({"values": [1.0, 2.0], "weights": [1.0]}, 1.0, "weights must be 2 numbers"),
    ({"values": [1.0, 2.0], "weights": [0.0, 0.0]}, 1.0, "weights must sum to more than 0"),
    ({"values": [1.0, 2.0], "weights": [1.0, -1.0]}, 1.0, "weights must be finite and >= 0"),
    ({"values": [1.0, "two"]}, 1.0, "values[1] = 'two' is a string, the nominal is a float"),
    ({"values": [[1.0, 0.0]]}, [1.0, 0.0, 0.0], "values[0] = [1.0, 0.0] is 2 numbers, the nominal is 3 numbers"),
    ({"values": [True]}, 2, "values[0] = True is a boolean, the nominal is an integer"),
])
def test_choice_refuses(params: dict[str, Any], nominal: Any, message: str) -> None:
    with pytest.raises(ValueError) as exc:
        dists.DISTRIBUTIONS["choice"].validate(params, nominal)
    assert message in str(exc.value)


# --- rotations and directions ---------------------------------------------------------------------


def scalar_cdf(w: np.ndarray) -> np.ndarray:
    """CDF of one component of a quaternion uniform on S^3 (uniform SO(3)): density (2/pi) sqrt(1 - w^2)."""
    w = np.clip(w, -1.0, 1.0)
    return 0.5 + (w * np.sqrt(1.0 - w * w) + np.arcsin(w)) / math.pi


def test_uniform_rotation_is_unit_and_uniform_over_so3() -> None:
    q = draws(dists.DISTRIBUTIONS["uniform_rotation"], [0.0, 1.0, 0.0, 0.0], {})
    assert np.all(np.abs(np.linalg.norm(q, axis=1) - 1.0) < 1e-15)
    for i in range(4):  # the scalar component (last) and every other one have the S^3 marginal
        assert sps.kstest(q[:, i], scalar_cdf).pvalue > KS_P, i
    # rotation angle: density (1 - cos t) / pi on [0, pi], CDF (t - sin t) / pi
    t = np.radians(quat.angle_deg(q))
    assert sps.kstest(t, lambda x: (x - np.sin(x)) / math.pi).pvalue > KS_P


def test_uniform_rotation_needs_a_unit_quaternion() -> None:
    d = dists.DISTRIBUTIONS["uniform_rotation"]
    with pytest.raises(ValueError, match="^uniform_rotation: needs a key whose value is 4 numbers; the nominal is a"):
        d.validate({}, 1.0)
    with pytest.raises(ValueError, match="needs a unit quaternion; the nominal .* has norm 2"):
        d.validate({}, [0.0, 0.0, 0.0, 2.0])
    with pytest.raises(ValueError, match="unknown parameter sigma .parameters: none."):
        d.validate({"sigma": 1.0}, [0.0, 0.0, 0.0, 1.0])


def test_uniform_ball_fills_the_ball() -> None:
    x = draws(dists.DISTRIBUTIONS["uniform_ball"], [0.0, 2.0, 0.0], {"radius": 1.0})
    r = np.linalg.norm(x - [0.0, 2.0, 0.0], axis=1)
    assert r.max() <= 1.0
    assert sps.kstest(r**3, "uniform").pvalue > KS_P  # uniform in the ball: (r / R)^3 uniform
    assert_mean_std(x, [0.0, 2.0, 0.0], math.sqrt(1.0 / 5.0))  # per-axis variance of the unit ball: 1/5
    c = draws(dists.DISTRIBUTIONS["uniform_ball"], [0.0, 0.0, 0.0], {"radius": 0.5, "center": [1.0, 1.0, 1.0]})
    assert np.linalg.norm(c - 1.0, axis=1).max() <= 0.5
    with pytest.raises(ValueError, match="radius must be > 0"):
        dists.DISTRIBUTIONS["uniform_ball"].validate({"radius": 0.0}, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="center is 2 numbers, the nominal is 3 numbers"):
        dists.DISTRIBUTIONS["uniform_ball"].validate({"radius": 1.0, "center": [0.0, 0.0]}, [0.0, 0.0, 0.0])


def test_uniform_direction_is_uniform_on_the_sphere() -> None:
    x = draws(dists.DISTRIBUTIONS["uniform_direction"], [3.0, 0.0, 4.0], {})
    assert np.all(np.abs(np.linalg.norm(x, axis=1) - 5.0) < 1e-12)  # the nominal's norm
    u = x / 5.0
    for i in range(3):  # Archimedes: every coordinate of a uniform unit vector is uniform in [-1, 1]
        assert sps.kstest(u[:, i], sps.uniform(-1, 2).cdf).pvalue > KS_P
    assert np.linalg.norm(u.mean(axis=0)) < SE * math.sqrt(1.0 / (3 * N)) * math.sqrt(3)
    y = draws(dists.DISTRIBUTIONS["uniform_direction"], [0.0, 0.0, 0.0], {"norm": 2.0}, n=100)
    assert np.allclose(np.linalg.norm(y, axis=1), 2.0)
    with pytest.raises(ValueError, match="the nominal is the zero vector: give norm"):
        dists.DISTRIBUTIONS["uniform_direction"].validate({}, [0.0, 0.0, 0.0])


def test_misalignment_of_a_direction() -> None:
    mis = dists.DISTRIBUTIONS["misalignment"]
    a = np.array([0.816496580927726, 0.0, 0.577350269189626])
    x = draws(mis, a.tolist(), {"max_deg": 2.0})
    ang = angle_between_deg(x, np.tile(a, (N, 1)))
    assert ang.max() <= 2.0 + 1e-9
    assert sps.kstest(ang, sps.uniform(0, 2.0).cdf).pvalue > KS_P  # the angle is uniform in [0, max]
    assert np.allclose(np.linalg.norm(x, axis=1), np.linalg.norm(a), rtol=0, atol=1e-15)
    # the tilt direction is uniform about the axis: the mean tilt is zero (each tilt is at most 2 deg)
    assert np.linalg.norm((x - a).mean(axis=0)) < SE * math.radians(2.0) / math.sqrt(N)
    # sigma_deg: two perpendicular components N(0, sigma^2): the tilt angle is Rayleigh(sigma)
    y = draws(mis, [0.0, 0.0, 2.0], {"sigma_deg": 0.5})
    tilt = angle_between_deg(y, np.tile([0.0, 0.0, 1.0], (N, 1)))
    assert sps.kstest(tilt, sps.rayleigh(scale=0.5).cdf).pvalue > KS_P
    assert_mean_std(np.degrees(y[:, :2] / 2.0), [0.0, 0.0], [0.5, 0.5])  # small angles: x, y = 2 theta


def test_misalignment_of_a_quaternion() -> None:
    mis = dists.DISTRIBUTIONS["misalignment"]
    q0 = [0.0, 0.7071067811865476, 0.0, 0.7071067811865476]
    x = draws(mis, q0, {"max_deg": 1.0})
    assert np.all(np.abs(np.linalg.norm(x, axis=1) - 1.0) < 1e-15)
    dq = quat.mul(quat.conj(np.tile(q0, (N, 1))), x)  # q' = q0 (x) dq
    ang = quat.angle_deg(dq)
    assert ang.max() <= 1.0 + 1e-9
    assert sps.kstest(ang, sps.uniform(0, 1.0).cdf).pvalue > KS_P
    # sigma per axis of the rotation vector, in the axes q maps to
    y = draws(mis, q0, {"sigma_deg": [0.01, 0.02, 0.1]})
    dq = quat.mul(quat.conj(np.tile(q0, (N, 1))), y)
    theta_deg = np.degrees(2.0 * dq[:, :3] * np.sign(dq[:, 3:4]))
    assert_mean_std(theta_deg, [0.0, 0.0, 0.0], [0.01, 0.02, 0.1])


@pytest.mark.parametrize("params, nominal, message", [
    ({"max_deg": 0.0}, [1.0, 0.0, 0.0], "max_deg must be > 0"),
    ({"max_deg": 181.0}, [1.0, 0.0, 0.0], "max_deg must be <= 180"),
    ({"sigma_deg": -1.0}, [1.0, 0.0, 0.0], "sigma_deg must be >= 0"),
    ({"sigma_deg": [1.0, 1.0, 1.0]}, [1.0, 0.0, 0.0], "sigma_deg must be a finite number"),
    ({"sigma_deg": 1.0, "max_deg": 1.0}, [1.0, 0.0, 0.0], "exactly one of sigma_deg or max_deg"),
    ({"sigma_deg": 1.0}, 1.0, "needs a direction (3 numbers) or a unit quaternion (4 numbers); the nominal is a float"),
    ({"sigma_deg": 1.0}, [0.0, 0.0, 0.0], "the nominal direction is the zero vector"),
    ({"sigma_deg": 1.0}, [0.0, 0.0, 0.0, 0.5], "unit quaternion"),
])
def test_misalignment_refuses(params: dict[str, Any], nominal: Any, message: str) -> None:
    with pytest.raises(ValueError) as exc:
        dists.DISTRIBUTIONS["misalignment"].validate(params, nominal)
    assert message in str(exc.value)


# --- wheel failure --------------------------------------------------------------------------------


SCENARIO_3_WHEELS = {"actuators": {"wheel": [{}, {}, {}]}}


def test_wheel_failure_probability_wheels_and_times() -> None:
    wf = dists.DISTRIBUTIONS["wheel_failure"]
    params = {"mode": "stuck", "time_s": {"low": 50.0, "high": 250.0}, "probability": 0.3}
    wf.validate(params, None, scenario=SCENARIO_3_WHEELS)
    params = wf.defaults(params, None, SCENARIO_3_WHEELS)
    assert params["wheels"] == [0, 1, 2]  # default: every wheel of the scenario
    rng = np.random.default_rng(9)
    got = [wf.sample(rng, None, params) for _ in range(N)]
    failed = [g for g in got if g is not None]
    assert abs(len(failed) / N - 0.3) <= SE * math.sqrt(0.3 * 0.7 / N)
    assert all(set(g) == {"wheels", "mode", "time_s"} and g["mode"] == "stuck" and len(g["wheels"]) == 1
               and isinstance(g["time_s"], float) and 50.0 <= g["time_s"] <= 250.0 for g in failed)
    counts = np.bincount([g["wheels"][0] for g in failed], minlength=3) / len(failed)
    assert np.all(np.abs(counts - 1 / 3) <= SE * math.sqrt(2 / 9 / len(failed)))
    t = np.array([g["time_s"] for g in failed])
    assert sps.kstest(t, sps.uniform(50.0, 200.0).cdf).pvalue > KS_P
    one = wf.sample(rng, None, {"mode": "no_torque", "time_s": 12, "wheels": [2]})
    assert one == {"wheels": [2], "mode": "no_torque", "time_s": 12.0}


def test_wheel_failure_draws_the_same_numbers_with_or_without_a_failure() -> None:
    wf = dists.DISTRIBUTIONS["wheel_failure"]
    nexts = []
    for p in (0.0, 1.0):
        rng = np.random.default_rng(4)
        wf.sample(rng, None, {"mode": "stuck", "time_s": {"low": 0.0, "high": 1.0}, "wheels": [0, 1], "probability": p})
        nexts.append(rng.random())
    assert nexts[0] == nexts[1]


@pytest.mark.parametrize("params, message", [
    ({"mode": "broken", "time_s": 1.0}, "mode must be one of 'stuck', 'no_torque'"),
    ({"mode": "stuck"}, "missing parameter time_s"),
    ({"mode": "stuck", "time_s": -1.0}, "time_s must be >= 0"),
    ({"mode": "stuck", "time_s": {"low": 5.0, "high": 1.0}}, "time_s needs low <= high"),
    ({"mode": "stuck", "time_s": {"low": 5.0}}, "time_s must be a number or { low, high }"),
    ({"mode": "stuck", "time_s": 1.0, "probability": 1.5}, "probability must be <= 1"),
    ({"mode": "stuck", "time_s": 1.0, "probability": -0.1}, "probability must be >= 0"),
    ({"mode": "stuck", "time_s": 1.0, "wheels": [3]}, "the scenario has 3 wheel(s), indices 0..2"),
    ({"mode": "stuck", "time_s": 1.0, "wheels": []}, "wheels must be a non-empty array of wheel indices"),
    ({"mode": "stuck", "time_s": 1.0, "wheels": [1, 1]}, "wheels lists an index twice"),
])
def test_wheel_failure_refuses(params: dict[str, Any], message: str) -> None:
    with pytest.raises(ValueError) as exc:
        dists.DISTRIBUTIONS["wheel_failure"].validate(params, None, scenario=SCENARIO_3_WHEELS)
    assert message in str(exc.value) and str(exc.value).startswith("wheel_failure: ")


def test_samples_are_a_function_of_the_stream() -> None:
    """Deterministic given the Generator: the same seed gives the same values for every distribution."""
    cases: list[tuple[str, Any, dict[str, Any]]] = [
        ("normal", [1.0, 2.0], {"sigma": 0.1, "truncate_sigma": 2}), ("uniform", 1.0, {"low": 0, "high": 2}),
        ("choice", 1.0, {"values": [1.0, 2.0]}), ("uniform_rotation", [0.0, 0.0, 0.0, 1.0], {}),
        ("uniform_ball", [0.0, 0.0, 0.0], {"radius": 1.0}), ("uniform_direction", [1.0, 0.0, 0.0], {}),
        ("misalignment", [0.0, 0.0, 0.0, 1.0], {"max_deg": 1.0}),
        ("wheel_failure", None, {"mode": "stuck", "time_s": {"low": 0.0, "high": 9.0}, "wheels": [0, 1]}),
    ]
    for name, nominal, params in cases:
        a = [dists.DISTRIBUTIONS[name].sample(np.random.default_rng(11), nominal, params) for _ in range(2)]
        assert a[0] == a[1], name
    assert dists.INERTIA_NORMAL.sample(np.random.default_rng(2), UYS1_J, {"rel_sigma": 0.1}) == \
        dists.INERTIA_NORMAL.sample(np.random.default_rng(2), UYS1_J, {"rel_sigma": 0.1})
