"""The distributions of a Monte Carlo campaign's ``[disperse]`` table (mc/campaign.py).

Every distribution is an object of this module with two methods:

* ``validate(params, nominal, *, scenario=None)``: raises ValueError (a one-line message, without the key:
  the campaign adds it) when a parameter is unknown, missing or invalid, or when the distribution cannot
  produce a value of the nominal's type and shape. ``params`` is the distribution's inline table without
  ``dist``; ``nominal`` the value at the key in the nominal scenario (None when the scenario does not set the
  key, allowed for ``fsw.*`` keys only: the distributions that need a nominal then say so); ``scenario`` the
  nominal scenario document (wheel_failure counts its wheels).
* ``sample(rng, nominal, params)``: one value, a TOML-compatible Python value (float, int, str, bool, list
  of them, list of lists, a dict for wheel_failure), a deterministic function of the numpy Generator's
  stream. normal, uniform, uniform_ball, uniform_direction and misalignment give floats even for an
  integer nominal (use choice for an integer key).

Distributions (parameters; element-wise ones apply to a number or to every element of an array of numbers,
a parameter being a number for every element or an array of the value's shape):

normal
    ``sigma`` (absolute) or ``rel_sigma`` (times |nominal|, element-wise), optional ``mean`` (default: the
    nominal), optional truncation ``truncate = [lo, hi]`` (absolute bounds, each a number or an array) or
    ``truncate_sigma = n`` (mean +- n sigma); a bound may be -inf or inf (one-sided). Truncated values are
    drawn by inversion (scipy.stats.truncnorm, one uniform per element, no rejection loop) and never leave
    [lo, hi].
normal on an inertia key (``spacecraft.inertia_kg_m2``, ``faults.true_inertia_kg_m2``, ``fsw.model.inertia_kg_m2``)
    keeps the matrix symmetric positive definite and physical: see InertiaNormal.
uniform
    ``low``, ``high`` (numbers or arrays), low <= high.
choice
    ``values`` (a non-empty array of values of the key's type and shape), optional ``weights`` (as many,
    >= 0, sum > 0).
uniform_rotation
    no parameter; a unit quaternion uniformly distributed over the rotations (Shoemake's method, vector part
    first, scalar last), for a 4-element key whose nominal is a unit quaternion.
uniform_ball
    ``radius`` > 0, ``center`` (default: the nominal vector): uniform in the ball of that radius.
uniform_direction
    ``norm`` > 0 (default: the nominal's norm; a zero nominal needs it): uniform on the sphere times norm.
misalignment
    a small rotation of the nominal: ``sigma_deg`` or ``max_deg``, see Misalignment.
wheel_failure
    only for the key ``faults.wheel``: ``mode = "stuck" | "no_torque"``, ``time_s`` (a number or
    ``{ low, high }``, uniform), optional ``wheels`` (the indices to draw one from; default every wheel of the
    scenario), optional ``probability`` (default 1). The value is ``{ wheels = [i], mode, time_s }``, or
    None for a case without failure; the campaign appends it to the case's ``[[faults.wheel]]``.
"""

from __future__ import annotations

import copy
import math
import re
from typing import Any, ClassVar, Mapping

import numpy as np
from numpy.typing import NDArray
from scipy import stats as sps

from .. import quat

# Keys whose values the sim's loader checks and transforms as a whole (sim/src/scenario_toml.cpp): unit
# quaternions (normalised), non-zero directions (normalised) and inertia matrices (3 numbers -> 3x3).
QUATERNION_KEYS = re.compile(r"initial\.q_BN|sensors\.star_tracker\.q_SB")
UNIT_VECTOR_KEYS = re.compile(r"(actuators|fsw\.model)\.wheel\[\d+\]\.axis_B"
                              r"|environment\.sun_N|environment\.srp\.normal_B")
INERTIA_KEYS = re.compile(r"spacecraft\.inertia_kg_m2|faults\.true_inertia_kg_m2|fsw\.model\.inertia_kg_m2")
WHEEL_FAILURE_KEY = "faults.wheel"

QUAT_UNIT_TOL = 1e-6          # the loader's tolerance on |q| - 1
INERTIA_SYM_TOL = 1e-9        # the loader's symmetry tolerance, relative to the largest element
INERTIA_TRUNCATE_SIGMA = 3.0  # principal moments are dispersed with z truncated at +-3
INERTIA_MAX_DRAWS = 100       # draws of the principal moments before giving up on the triangle inequality
WHEEL_MODES = ("stuck", "no_torque")

FloatArray = NDArray[np.float64]


def is_number(v: Any) -> bool:
    """An int or a float, not a bool."""
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def numeric(v: Any) -> FloatArray | None:
    """A number or a rectangular (nested) array of numbers as a float array; None for anything else."""
    if is_number(v):
        return np.asarray(float(v))
    if not isinstance(v, list) or not v:
        return None
    parts = [numeric(e) for e in v]
    if any(p is None for p in parts):
        return None
    arrays = [p for p in parts if p is not None]
    if any(p.shape != arrays[0].shape for p in arrays):
        return None
    return np.stack(arrays)


def describe(v: Any) -> str:
    """What a value is, for messages: 'a float', '3 numbers', 'a 3x3 array of numbers', 'a string', ..."""
    if v is None:
        return "not set"
    a = numeric(v)
    if a is not None:
        if a.ndim == 0:
            return "an integer" if isinstance(v, int) else "a float"
        if a.ndim == 1:
            return f"{a.shape[0]} number{'s' if a.shape[0] != 1 else ''}"
        return f"a {'x'.join(str(n) for n in a.shape)} array of numbers"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return f"an array of {len(v)} value(s)" if v else "an empty array"
    return type(v).__name__


def compatible(value: Any, nominal: Any) -> bool:
    """value can stand where the nominal is: numbers for numbers (an integer for a float and back: the loader
    accepts integers for numbers), a boolean for a boolean, a string for a string, an array of the same length
    (of arrays of numbers: the same shape) with compatible elements, a table for a table."""
    if is_number(nominal):
        return is_number(value)
    if isinstance(nominal, bool):
        return isinstance(value, bool)
    if isinstance(nominal, str):
        return isinstance(value, str)
    if isinstance(nominal, dict):
        return isinstance(value, dict)
    if isinstance(nominal, list):
        if not isinstance(value, list):
            return False
        if numeric(nominal) is None and all(not isinstance(e, list) and not is_number(e) for e in nominal) \
                and nominal and value:
            # an array of strings, booleans or tables (e.g. exclusion_box.axes): its length may differ
            return all(compatible(e, nominal[0]) for e in value)
        return len(value) == len(nominal) and all(compatible(v, n) for v, n in zip(value, nominal))
    return False


def _fmt(x: Any) -> str:
    if isinstance(x, np.ndarray):
        return str(x.tolist())
    return repr(x)


def _number(params: Mapping[str, Any], name: str, *, lo: float | None = None, lo_open: bool = False,
            hi: float | None = None, hi_open: bool = False) -> float:
    v = params[name]
    if not is_number(v) or not math.isfinite(float(v)):
        raise ValueError(f"{name} must be a finite number, got {_fmt(v)}")
    x = float(v)
    if lo is not None and (x < lo or (lo_open and x == lo)):
        raise ValueError(f"{name} must be {'>' if lo_open else '>='} {lo:g}, got {_fmt(v)}")
    if hi is not None and (x > hi or (hi_open and x == hi)):
        raise ValueError(f"{name} must be {'<' if hi_open else '<='} {hi:g}, got {_fmt(v)}")
    return x


def _elementwise(params: Mapping[str, Any], name: str, shape: tuple[int, ...], *, nonneg: bool = False,
                 infinite: bool = False) -> FloatArray:
    """A parameter given as a number (for every element) or as an array of the value's shape (finite unless
    infinite is allowed; never nan)."""
    v = params[name]
    a = numeric(v)
    if a is None or (a.ndim > 0 and a.shape != shape):
        want = "a number" if not shape else f"a number or an array of shape {list(shape)} (the value's)"
        raise ValueError(f"{name} must be {want}, got {_fmt(v)}")
    if np.any(np.isnan(a)) or (not infinite and not np.all(np.isfinite(a))):
        raise ValueError(f"{name} must be {'a number, not nan' if infinite else 'finite'}, got {_fmt(v)}")
    if nonneg and np.any(a < 0):
        raise ValueError(f"{name} must be >= 0, got {_fmt(v)}")
    return np.array(np.broadcast_to(a, shape), dtype=np.float64)


def _vector(nominal: Any, *, length: int | None = None) -> FloatArray:
    a = numeric(nominal)
    if a is None or a.ndim != 1 or (length is not None and a.shape[0] != length):
        want = f"{length} numbers" if length is not None else "a vector (an array of numbers)"
        raise ValueError(f"needs a key whose value is {want}; the nominal is {describe(nominal)}")
    return a


def _out(a: FloatArray) -> Any:
    """A float array as TOML-compatible Python (float, list of floats, list of lists)."""
    return float(a) if a.ndim == 0 else a.tolist()


def _unit(v: FloatArray) -> FloatArray:
    return v / np.linalg.norm(v)


def _perpendicular_basis(a: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Two unit vectors perpendicular to a and to each other (deterministic in a)."""
    a = _unit(a)
    helper = np.zeros(3)
    helper[int(np.argmin(np.abs(a)))] = 1.0
    e1 = _unit(np.asarray(np.cross(a, helper), dtype=np.float64))
    return e1, np.asarray(np.cross(a, e1), dtype=np.float64)


def _rotation_matrix(theta: FloatArray) -> FloatArray:
    """The rotation of a vector by the rotation vector theta (Rodrigues), rad."""
    angle = float(np.linalg.norm(theta))
    if angle == 0.0:
        return np.eye(3)
    k = theta / angle
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.asarray(np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K), dtype=np.float64)


def _quat_of_rotation_vector(theta: FloatArray) -> FloatArray:
    angle = float(np.linalg.norm(theta))
    if angle == 0.0:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return np.concatenate([math.sin(angle / 2.0) * theta / angle, [math.cos(angle / 2.0)]])


def _check_unit_quaternion(nominal: Any) -> None:
    q = _vector(nominal, length=4)
    if abs(float(np.linalg.norm(q)) - 1.0) > QUAT_UNIT_TOL:
        raise ValueError(f"needs a unit quaternion; the nominal {_fmt(nominal)} has norm "
                         f"{float(np.linalg.norm(q)):.9g}")


class Distribution:
    """Base: parameter names (required, optional, groups of which exactly one / at most one is given)."""

    name: ClassVar[str] = ""
    required: ClassVar[tuple[str, ...]] = ()
    optional: ClassVar[tuple[str, ...]] = ()
    exactly_one: ClassVar[tuple[tuple[str, ...], ...]] = ()
    at_most_one: ClassVar[tuple[tuple[str, ...], ...]] = ()

    def parameters(self) -> tuple[str, ...]:
        names = list(self.required) + list(self.optional)
        for g in self.exactly_one + self.at_most_one:
            names += [n for n in g if n not in names]
        return tuple(names)

    def validate(self, params: Mapping[str, Any], nominal: Any, *, scenario: Mapping[str, Any] | None = None) -> None:
        allowed = self.parameters()
        unknown = [p for p in params if p not in allowed]
        if unknown:
            listed = ", ".join(allowed) if allowed else "none"
            raise ValueError(f"{self.name}: unknown parameter{'s' if len(unknown) > 1 else ''} "
                             f"{', '.join(unknown)} (parameters: {listed})")
        missing = [p for p in self.required if p not in params]
        if missing:
            raise ValueError(f"{self.name}: missing parameter{'s' if len(missing) > 1 else ''} {', '.join(missing)}")
        for g in self.exactly_one:
            given = [p for p in g if p in params]
            if len(given) != 1:
                raise ValueError(f"{self.name}: give exactly one of {' or '.join(g)}"
                                 + (f" (got {', '.join(given)})" if given else ""))
        for g in self.at_most_one:
            given = [p for p in g if p in params]
            if len(given) > 1:
                raise ValueError(f"{self.name}: give at most one of {' or '.join(g)} (got {', '.join(given)})")
        try:
            self._validate(params, nominal, scenario)
        except ValueError as exc:
            raise ValueError(f"{self.name}: {exc}") from None

    def _validate(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> None:
        raise NotImplementedError

    def defaults(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> dict[str, Any]:
        """params with the defaults that depend on the scenario filled in (validate first)."""
        return dict(params)

    def sample(self, rng: np.random.Generator, nominal: Any, params: Mapping[str, Any]) -> Any:
        raise NotImplementedError


class Normal(Distribution):
    """Element-wise normal around the nominal (or ``mean``), optionally truncated (by inversion)."""

    name = "normal"
    optional = ("mean",)
    exactly_one = (("sigma", "rel_sigma"),)
    at_most_one = (("truncate", "truncate_sigma"),)

    def _location(self, params: Mapping[str, Any], nominal: Any) -> FloatArray:
        if "mean" in params:
            m = numeric(params["mean"])
            if m is None or not np.all(np.isfinite(m)):
                raise ValueError(f"mean must be a finite number or an array of numbers, got {_fmt(params['mean'])}")
            if nominal is not None:
                n = numeric(nominal)
                if n is None or n.shape != m.shape:
                    raise ValueError(f"mean is {describe(params['mean'])}, the nominal is {describe(nominal)}")
            return m
        if nominal is None:
            raise ValueError("the key is not in the scenario: give mean (or set the key in the scenario)")
        n = numeric(nominal)
        if n is None:
            raise ValueError(f"needs a number or an array of numbers; the nominal is {describe(nominal)}")
        return n

    def _sigma(self, params: Mapping[str, Any], mean: FloatArray) -> FloatArray:
        if "sigma" in params:
            return _elementwise(params, "sigma", mean.shape, nonneg=True)
        return np.asarray(_elementwise(params, "rel_sigma", mean.shape, nonneg=True) * np.abs(mean), dtype=np.float64)

    def _bounds(self, params: Mapping[str, Any], mean: FloatArray,
                sigma: FloatArray) -> tuple[FloatArray, FloatArray] | None:
        if "truncate_sigma" in params:
            n = _number(params, "truncate_sigma", lo=0.0, lo_open=True)
            return mean - n * sigma, mean + n * sigma
        if "truncate" in params:
            t = params["truncate"]
            if not isinstance(t, list) or len(t) != 2:
                raise ValueError(f"truncate must be [lo, hi], got {_fmt(t)}")
            lo = _elementwise({"truncate lo": t[0]}, "truncate lo", mean.shape, infinite=True)
            hi = _elementwise({"truncate hi": t[1]}, "truncate hi", mean.shape, infinite=True)
            if np.any(lo >= hi):
                raise ValueError(f"truncate [lo, hi] needs lo < hi, got {_fmt(t)}")
            return lo, hi
        return None

    def _validate(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> None:
        mean = self._location(params, nominal)
        sigma = self._sigma(params, mean)
        bounds = self._bounds(params, mean, sigma)
        if bounds is not None:
            lo, hi = bounds
            if np.any((sigma == 0) & ((mean < lo) | (mean > hi))):
                raise ValueError("an element with sigma 0 has its mean outside truncate [lo, hi]")

    def sample(self, rng: np.random.Generator, nominal: Any, params: Mapping[str, Any]) -> Any:
        mean = self._location(params, nominal)
        sigma = self._sigma(params, mean)
        bounds = self._bounds(params, mean, sigma)
        if bounds is None:
            return _out(mean + sigma * rng.standard_normal(mean.shape))
        lo, hi = bounds
        u = rng.random(mean.shape)
        live = sigma > 0
        safe = np.where(live, sigma, 1.0)
        z = sps.truncnorm.ppf(u, np.where(live, (lo - mean) / safe, -1.0), np.where(live, (hi - mean) / safe, 1.0))
        x = np.where(live, mean + sigma * z, mean)
        return _out(np.clip(x, lo, hi))  # rounding of mean + sigma z never steps past a bound


def principal_moments(J: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Principal moments and axes (columns) of a symmetric 3x3 inertia: a diagonal matrix gives its diagonal
    and the identity (so that it stays diagonal, even with two equal moments), any other the eigenvalues in
    ascending order and the eigenvectors."""
    if np.array_equal(J, np.diag(np.diag(J))):
        return np.diag(J).astype(float), np.eye(3)
    l, V = np.linalg.eigh(0.5 * (J + J.T))
    return l, V


def is_physical(l: FloatArray) -> bool:
    """Principal moments of a rigid body: all > 0 and the largest at most the sum of the others."""
    s = np.sort(l)
    return bool(s[0] > 0 and s[2] <= s[0] + s[1])


def inertia_matrix(nominal: Any) -> FloatArray:
    """3 numbers (diagonal) or a 3x3 array as a 3x3 matrix; ValueError for anything else."""
    a = numeric(nominal)
    if a is None or a.shape not in ((3,), (3, 3)):
        raise ValueError(f"an inertia is 3 numbers (diagonal) or a 3x3 array; the nominal is {describe(nominal)}")
    return np.diag(a) if a.shape == (3,) else a


class InertiaNormal(Distribution):
    """normal on an inertia key: the principal moments are dispersed, the matrix stays symmetric positive
    definite and physical.

    Parameters: ``sigma`` [kg m^2] or ``rel_sigma`` (numbers), optional ``axes_sigma_deg``.

    The nominal J (3 numbers or 3x3; symmetric to the loader's 1e-9, positive definite and physical) is
    decomposed as J = V diag(l) V^T (a diagonal nominal: l its diagonal, V = I, so that it stays diagonal
    even with two equal moments). Each principal moment is drawn as l_i' = l_i (1 + rel_sigma z_i) or
    l_i' = l_i + sigma z_i, z_i standard normal truncated to [-3, 3] (by inversion, independent per moment).
    rel_sigma must be < 1/3 and sigma < l_min / 3, so l_i' > 0 always. With ``axes_sigma_deg`` the
    principal axes are turned by a small rotation R of rotation vector ~ N(0, axes_sigma_deg^2 I) in body
    axes (V' = R V); without it V' = V. When the new moments violate the triangle inequality
    (l_max <= l_a + l_b) the moments (and the rotation) are drawn again from the same stream, at most 100
    times; then the case cannot be made (ValueError). The value is J' = V' diag(l') V'^T as a 3x3 array of
    arrays, made exactly symmetric ((J' + J'^T) / 2), whatever the nominal's form.
    """

    name = "normal"
    optional = ("axes_sigma_deg",)
    exactly_one = (("sigma", "rel_sigma"),)

    def _parts(self, params: Mapping[str, Any], nominal: Any) -> tuple[FloatArray, FloatArray, FloatArray, float]:
        """(moments, axes, sigma per moment, axes sigma rad)."""
        if nominal is None:
            raise ValueError("the key is not in the scenario: an inertia is dispersed around its nominal")
        J = inertia_matrix(nominal)
        if not np.all(np.isfinite(J)):
            raise ValueError("the nominal inertia is not finite")
        if np.max(np.abs(J - J.T)) > INERTIA_SYM_TOL * np.max(np.abs(J)):
            raise ValueError("the nominal inertia is not symmetric")
        l, V = principal_moments(J)
        if l[0] <= 0:
            raise ValueError(f"the nominal inertia is not positive definite (principal moments {_fmt(l)})")
        if not is_physical(l):
            raise ValueError(f"the nominal principal moments {_fmt(l)} violate the triangle inequality")
        if "rel_sigma" in params:
            rel = _number(params, "rel_sigma", lo=0.0)
            if rel >= 1.0 / INERTIA_TRUNCATE_SIGMA:
                raise ValueError(f"rel_sigma must be < 1/3 (z is truncated at 3 sigma, the moments must stay > 0), "
                                 f"got {_fmt(params['rel_sigma'])}")
            sigma = rel * l
        else:
            s = _number(params, "sigma", lo=0.0)
            if INERTIA_TRUNCATE_SIGMA * s >= float(l.min()):
                raise ValueError(f"sigma must be < the smallest principal moment / 3 = {float(l.min()) / 3:.6g} "
                                 f"kg m^2 (z is truncated at 3 sigma, the moments must stay > 0), got {_fmt(s)}")
            sigma = np.full(3, s)
        axes = _number(params, "axes_sigma_deg", lo=0.0) if "axes_sigma_deg" in params else 0.0
        return l, V, sigma, math.radians(axes)

    def _validate(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> None:
        self._parts(params, nominal)

    def sample(self, rng: np.random.Generator, nominal: Any, params: Mapping[str, Any]) -> Any:
        l, V, sigma, axes_sigma = self._parts(params, nominal)
        t = INERTIA_TRUNCATE_SIGMA
        for _ in range(INERTIA_MAX_DRAWS):
            z = sps.truncnorm.ppf(rng.random(3), -t, t)
            lp = l + sigma * z
            W = _rotation_matrix(rng.normal(0.0, axes_sigma, 3)) @ V if axes_sigma > 0 else V
            J = W @ np.diag(lp) @ W.T
            J = 0.5 * (J + J.T)
            if is_physical(principal_moments(J)[0]):
                return J.tolist()
        raise ValueError(f"normal: no physical inertia in {INERTIA_MAX_DRAWS} draws of the principal moments "
                         f"around {_fmt(l)} (the triangle inequality l_max <= l_a + l_b failed every time): "
                         "reduce sigma/rel_sigma")


class Uniform(Distribution):
    """Element-wise uniform in [low, high]."""

    name = "uniform"
    required = ("low", "high")

    def _shape(self, params: Mapping[str, Any], nominal: Any) -> tuple[int, ...]:
        if nominal is None:
            shapes = [numeric(params[p]) for p in ("low", "high")]
            if any(s is None for s in shapes):
                raise ValueError(f"low and high must be numbers or arrays of numbers, got {_fmt(params['low'])}, "
                                 f"{_fmt(params['high'])}")
            try:
                return tuple(np.broadcast_shapes(*(s.shape for s in shapes if s is not None)))
            except ValueError:
                raise ValueError(f"low {_fmt(params['low'])} and high {_fmt(params['high'])} have different "
                                 "shapes") from None
        n = numeric(nominal)
        if n is None:
            raise ValueError(f"needs a number or an array of numbers; the nominal is {describe(nominal)}")
        return n.shape

    def _bounds(self, params: Mapping[str, Any], nominal: Any) -> tuple[FloatArray, FloatArray]:
        shape = self._shape(params, nominal)
        lo = _elementwise(params, "low", shape)
        hi = _elementwise(params, "high", shape)
        if np.any(lo > hi):
            raise ValueError(f"low must be <= high, got low {_fmt(params['low'])}, high {_fmt(params['high'])}")
        return lo, hi

    def _validate(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> None:
        self._bounds(params, nominal)

    def sample(self, rng: np.random.Generator, nominal: Any, params: Mapping[str, Any]) -> Any:
        lo, hi = self._bounds(params, nominal)
        return _out(np.clip(lo + (hi - lo) * rng.random(lo.shape), lo, hi))


class Choice(Distribution):
    """One of ``values`` (optionally ``weights``)."""

    name = "choice"
    required = ("values",)
    optional = ("weights",)

    def _p(self, params: Mapping[str, Any]) -> FloatArray | None:
        if "weights" not in params:
            return None
        w = numeric(params["weights"])
        n = len(params["values"])
        if w is None or w.ndim != 1 or w.shape[0] != n:
            raise ValueError(f"weights must be {n} numbers (one per value), got {_fmt(params['weights'])}")
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ValueError(f"weights must be finite and >= 0, got {_fmt(params['weights'])}")
        if not w.sum() > 0:
            raise ValueError(f"weights must sum to more than 0, got {_fmt(params['weights'])}")
        return np.asarray(w / w.sum(), dtype=np.float64)

    def _validate(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> None:
        values = params["values"]
        if not isinstance(values, list) or not values:
            raise ValueError(f"values must be a non-empty array, got {_fmt(values)}")
        if nominal is not None:
            for i, v in enumerate(values):
                if not compatible(v, nominal):
                    raise ValueError(f"values[{i}] = {_fmt(v)} is {describe(v)}, the nominal is {describe(nominal)}")
        self._p(params)

    def sample(self, rng: np.random.Generator, nominal: Any, params: Mapping[str, Any]) -> Any:
        values = params["values"]
        p = self._p(params)
        u = rng.random()
        cdf = np.cumsum(p) if p is not None else np.arange(1, len(values) + 1) / len(values)
        i = min(int(np.searchsorted(cdf, u, side="right")), len(values) - 1)
        while p is not None and p[i] == 0:  # rounding of the cumulative sum never picks a zero weight
            i -= 1
        return copy.deepcopy(values[i])


class UniformRotation(Distribution):
    """A unit quaternion uniform over SO(3) (Shoemake, "Uniform random rotations", Graphics Gems III, 1992):
    u1, u2, u3 uniform in [0, 1), q = (sqrt(1-u1) sin 2pi u2, sqrt(1-u1) cos 2pi u2, sqrt(u1) sin 2pi u3,
    sqrt(u1) cos 2pi u3), vector part first, scalar last, normalised to the last bit."""

    name = "uniform_rotation"

    def _validate(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> None:
        if nominal is not None:
            _check_unit_quaternion(nominal)

    def sample(self, rng: np.random.Generator, nominal: Any, params: Mapping[str, Any]) -> Any:
        u1, u2, u3 = rng.random(3)
        a, b = math.sqrt(1.0 - u1), math.sqrt(u1)
        q = np.array([a * math.sin(2 * math.pi * u2), a * math.cos(2 * math.pi * u2),
                      b * math.sin(2 * math.pi * u3), b * math.cos(2 * math.pi * u3)])
        return _out(_unit(q))


class UniformBall(Distribution):
    """Uniform in the n-ball of ``radius`` around ``center`` (default: the nominal): a uniform direction
    times radius u^(1/n)."""

    name = "uniform_ball"
    required = ("radius",)
    optional = ("center",)

    def _center(self, params: Mapping[str, Any], nominal: Any) -> FloatArray:
        if "center" in params:
            c = numeric(params["center"])
            if c is None or c.ndim != 1 or not np.all(np.isfinite(c)):
                raise ValueError(f"center must be a vector of finite numbers, got {_fmt(params['center'])}")
            if nominal is not None:
                n = _vector(nominal)
                if n.shape != c.shape:
                    raise ValueError(f"center is {describe(params['center'])}, the nominal is {describe(nominal)}")
            return c
        if nominal is None:
            raise ValueError("the key is not in the scenario: give center (or set the key in the scenario)")
        return _vector(nominal)

    def _validate(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> None:
        _number(params, "radius", lo=0.0, lo_open=True)
        self._center(params, nominal)

    def sample(self, rng: np.random.Generator, nominal: Any, params: Mapping[str, Any]) -> Any:
        c = self._center(params, nominal)
        r = float(params["radius"])
        if c.shape[0] > 1:
            d = _unit(rng.standard_normal(c.shape[0]))
        else:
            d = np.array([1.0 if rng.random() < 0.5 else -1.0])
        return _out(c + r * rng.random() ** (1.0 / c.shape[0]) * d)


class UniformDirection(Distribution):
    """Uniform on the unit sphere (a normalised standard normal vector) times ``norm`` (default: the nominal's
    norm; a zero nominal needs ``norm``)."""

    name = "uniform_direction"
    optional = ("norm",)

    def _norm(self, params: Mapping[str, Any], nominal: Any) -> tuple[int, float]:
        if nominal is None:
            raise ValueError("the key is not in the scenario: its dimension is not known (set it in the scenario)")
        v = _vector(nominal)
        if v.shape[0] < 2:
            raise ValueError("needs a vector of at least 2 numbers")
        if "norm" in params:
            return v.shape[0], _number(params, "norm", lo=0.0, lo_open=True)
        n = float(np.linalg.norm(v))
        if n == 0.0:
            raise ValueError("the nominal is the zero vector: give norm")
        return v.shape[0], n

    def _validate(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> None:
        self._norm(params, nominal)

    def sample(self, rng: np.random.Generator, nominal: Any, params: Mapping[str, Any]) -> Any:
        dim, norm = self._norm(params, nominal)
        return _out(norm * _unit(rng.standard_normal(dim)))


class Misalignment(Distribution):
    """A small rotation of the nominal direction (3 numbers, non-zero) or attitude (a unit quaternion).

    Direction a (e.g. ``actuators.wheel[0].axis_B``): the rotation vector is perpendicular to a (a rotation
    about a would not move it): with ``sigma_deg`` its two components on an orthonormal basis (e1, e2) of the
    plane perpendicular to a are N(0, sigma^2) each (the tilt angle is Rayleigh(sigma)); with ``max_deg`` its
    angle is uniform in [0, max_deg] about the axis cos(phi) e1 + sin(phi) e2, phi uniform in [0, 2 pi). The
    value is R a (the nominal's norm is kept; the loader normalises).

    Quaternion q (e.g. ``sensors.star_tracker.q_SB``): q' = q (x) dq (first q, then dq: a rotation in the
    axes q maps to, the sensor axes for q_SB, as the sim's misalignment_deg), dq of the rotation vector
    theta: with ``sigma_deg`` (a number, or 3 numbers per axis) theta ~ N(0, diag sigma^2); with ``max_deg``
    the angle is uniform in [0, max_deg] about a uniformly random axis. max_deg is in (0, 180].
    """

    name = "misalignment"
    exactly_one = (("sigma_deg", "max_deg"),)

    def _kind(self, params: Mapping[str, Any], nominal: Any) -> str:
        if nominal is None:
            raise ValueError("the key is not in the scenario: a misalignment rotates the nominal")
        a = numeric(nominal)
        if a is not None and a.shape == (4,):
            _check_unit_quaternion(nominal)
            kind = "quaternion"
        elif a is not None and a.shape == (3,):
            if not np.linalg.norm(a) > 0:
                raise ValueError("the nominal direction is the zero vector")
            kind = "vector"
        else:
            raise ValueError(f"needs a direction (3 numbers) or a unit quaternion (4 numbers); the nominal is "
                             f"{describe(nominal)}")
        if "max_deg" in params:
            _number(params, "max_deg", lo=0.0, lo_open=True, hi=180.0)
        elif kind == "vector":
            _number(params, "sigma_deg", lo=0.0)
        else:
            _elementwise(params, "sigma_deg", (3,), nonneg=True)
        return kind

    def _validate(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> None:
        self._kind(params, nominal)

    def sample(self, rng: np.random.Generator, nominal: Any, params: Mapping[str, Any]) -> Any:
        kind = self._kind(params, nominal)
        v = np.asarray(nominal, dtype=float)
        if kind == "vector":
            e1, e2 = _perpendicular_basis(v)
            if "max_deg" in params:
                angle = math.radians(float(params["max_deg"])) * rng.random()
                phi = 2.0 * math.pi * rng.random()
                theta = angle * (math.cos(phi) * e1 + math.sin(phi) * e2)
            else:
                s = math.radians(float(params["sigma_deg"]))
                z = rng.standard_normal(2)
                theta = s * (z[0] * e1 + z[1] * e2)
            return _out(_rotation_matrix(theta) @ v)
        if "max_deg" in params:
            angle = math.radians(float(params["max_deg"])) * rng.random()
            theta = angle * _unit(rng.standard_normal(3))
        else:
            theta = np.radians(_elementwise(params, "sigma_deg", (3,))) * rng.standard_normal(3)
        return _out(_unit(quat.mul(v, _quat_of_rotation_vector(theta))))


class WheelFailure(Distribution):
    """One wheel failure per case (key ``faults.wheel``): with ``probability``, one wheel of ``wheels``
    (uniformly), failing in ``mode`` at ``time_s`` (a number or uniform in { low, high }). Every case draws
    the same numbers (failure or not, wheel, time), so the dispersions after it do not depend on the outcome."""

    name = "wheel_failure"
    required = ("mode", "time_s")
    optional = ("wheels", "probability")

    @staticmethod
    def scenario_wheels(scenario: Mapping[str, Any] | None) -> int | None:
        if scenario is None:
            return None
        acts = scenario.get("actuators")
        wheels = acts.get("wheel") if isinstance(acts, dict) else None
        return len(wheels) if isinstance(wheels, list) else 0

    @staticmethod
    def _time(params: Mapping[str, Any]) -> tuple[float, float]:
        t = params["time_s"]
        if isinstance(t, dict):
            extra = sorted(set(t) - {"low", "high"})
            if extra or "low" not in t or "high" not in t:
                raise ValueError(f"time_s must be a number or {{ low, high }}, got {_fmt(t)}")
            lo = _number(t, "low", lo=0.0)
            hi = _number(t, "high", lo=0.0)
            if lo > hi:
                raise ValueError(f"time_s needs low <= high, got {_fmt(t)}")
            return lo, hi
        x = _number(params, "time_s", lo=0.0)
        return x, x

    def _validate(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> None:
        if nominal is not None and not (isinstance(nominal, list) and all(isinstance(e, dict) for e in nominal)):
            raise ValueError(f"faults.wheel in the scenario must be an array of tables, it is {describe(nominal)}")
        if params["mode"] not in WHEEL_MODES:
            modes = ", ".join(repr(m) for m in WHEEL_MODES)
            raise ValueError(f"mode must be one of {modes}, got {_fmt(params['mode'])}")
        self._time(params)
        if "probability" in params:
            _number(params, "probability", lo=0.0, hi=1.0)
        n = self.scenario_wheels(scenario)
        if "wheels" in params:
            w = params["wheels"]
            if not isinstance(w, list) or not w or not all(isinstance(i, int) and not isinstance(i, bool) for i in w):
                raise ValueError(f"wheels must be a non-empty array of wheel indices, got {_fmt(w)}")
            if len(set(w)) != len(w):
                raise ValueError(f"wheels lists an index twice: {_fmt(w)}")
            if n is not None and any(i < 0 or i >= n for i in w):
                raise ValueError(f"wheels {_fmt(w)}: the scenario has {n} wheel(s), indices 0..{n - 1}")
        elif n == 0:
            raise ValueError("the scenario has no [[actuators.wheel]] to fail")

    def defaults(self, params: Mapping[str, Any], nominal: Any, scenario: Mapping[str, Any] | None) -> dict[str, Any]:
        out = dict(params)
        n = self.scenario_wheels(scenario)
        if "wheels" not in out and n:
            out["wheels"] = list(range(n))
        return out

    def sample(self, rng: np.random.Generator, nominal: Any, params: Mapping[str, Any]) -> Any:
        wheels = params["wheels"]
        lo, hi = self._time(params)
        u, r, s = rng.random(3)
        wheel = wheels[min(int(r * len(wheels)), len(wheels) - 1)]
        t = lo + (hi - lo) * s
        if not u < float(params.get("probability", 1.0)):
            return None
        return {"wheels": [int(wheel)], "mode": str(params["mode"]), "time_s": float(min(max(t, lo), hi))}


NORMAL = Normal()
INERTIA_NORMAL = InertiaNormal()
DISTRIBUTIONS: dict[str, Distribution] = {d.name: d for d in (
    NORMAL, Uniform(), Choice(), UniformRotation(), UniformBall(), UniformDirection(), Misalignment(),
    WheelFailure())}


def get(dist: str, key: str | None = None) -> Distribution:
    """The distribution called dist (for normal on an inertia key: InertiaNormal); KeyError if unknown."""
    if dist == "normal" and key is not None and INERTIA_KEYS.fullmatch(key):
        return INERTIA_NORMAL
    return DISTRIBUTIONS[dist]
