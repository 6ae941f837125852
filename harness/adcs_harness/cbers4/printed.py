"""The numbers the thesis prints [000 6.2-6.9, Tables 4-5] -- TRANSCRIBED DATA, not computed.

Entries are kept as the printed strings (decimal comma turned into a point, "a . 10^b" into "aeb") so that
the number of printed significant digits is known; ``value`` and ``matches`` interpret them.
"""

from __future__ import annotations

import math

_Z = "0"


def _row(*cells: str) -> list[str]:
    return list(cells)


# [000 6.2]
A: list[list[str]] = [
    _row(_Z, _Z, _Z, "1.00", _Z, _Z, _Z, _Z, _Z),
    _row(_Z, _Z, _Z, _Z, "1.00", _Z, _Z, _Z, _Z),
    _row(_Z, _Z, _Z, _Z, _Z, "1.00", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "-1.05", "1.05", "-1.05", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "1.05e-6", "-1.05e-6", "1.05e-6", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "1.05", "-1.05", "1.05", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "-6.90e-4", "-6.91e-7", "-6.91e-4", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "7.11e-4", "-7.11e-4", "7.11e-4", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "-2.69e-6", "2.70e-3", _Z, _Z, _Z, _Z),
]

# [000 6.3]
B: list[list[str]] = [
    _row(_Z, _Z, _Z), _row(_Z, _Z, _Z), _row(_Z, _Z, _Z),
    _row("-1.02e-4", "-1.05e-1", _Z),
    _row("1.02e-10", "1.05e-7", _Z),
    _row("1.02e-4", "1.05e-1", "-3.97e-4"),
    _row("1.00", _Z, _Z),
    _row(_Z, "1.00", _Z),
    _row(_Z, _Z, "1.00"),
]

# [000 6.4]: P(s) = s^9 + 1.016e-6 s^8 + 4.146e-6 s^7 (highest power first, s^9 ... s^0)
CHARPOLY: list[str] = ["1", "1.016e-6", "4.146e-6", _Z, _Z, _Z, _Z, _Z, _Z, _Z]

# [000 Table 4]: (real, imaginary, multiplicity, printed stability)
POLES: list[tuple[str, str, int, str]] = [
    ("-5.081e-7", "2.036e-3", 1, "Estavel"),
    ("-5.081e-7", "-2.036e-3", 1, "Estavel"),
    ("-9.407e-18", _Z, 1, "Estavel"),
    (_Z, _Z, 6, "Marginalmente estavel"),
]

# [000 Table 5]: first column s^9 ... s^0 (the other printed entries: 4.146e-6 in row s^9, zeros elsewhere)
ROUTH_FIRST_COLUMN: list[str] = ["1.000", "1.016e-6", "4.146e-6", "2.902e-5", "1.741e-4", "8.707e-4",
                                 "3.483e-3", "1.045e-2", "2.090e-2", "2.090e-2"]
ROUTH_S9_SECOND = "4.146e-6"

# [000 6.3 G_ij]: numerator coefficients over P(s), {power of s: printed coefficient}; i = output
# (psi, theta, phi, dpsi, dtheta, dphi), j = torque (Tx, Ty, Tz).
G: dict[str, dict[int, str]] = {
    "G11": {8: "1.36e-15", 7: "-1.02e-4", 6: "-3.22e-20"},
    "G21": {8: "1.99e-15", 7: "1.02e-10", 6: "2.45e-23"},
    "G31": {8: "3.40e-16", 7: "1.02e-4", 6: "-4.03e-10"},
    "G41": {8: "1.02e-4", 7: "1.03e-16"},
    "G51": {8: "1.02e-10", 7: "-6.38e-16"},
    "G61": {8: "1.02e-4", 7: "-4.03e-10"},
    "G12": {8: "9.20e-16", 7: "-1.05e-1", 6: "9.96e-17"},
    "G22": {8: "9.88e-16", 7: "1.00e-7", 6: "-9.46e-22"},
    "G32": {8: "6.06e-16", 7: "1.05e-1", 6: "-4.00e-7"},
    "G42": {8: "-1.05e-1", 7: "-3.00e-16"},
    "G52": {8: "1.00e-7", 7: "-1.68e-16"},
    "G62": {8: "1.05e-1", 7: "-4.00e-7"},
    "G13": {8: "4.76e-16", 7: "-8.66e-16", 6: "4.15e-4"},
    "G23": {8: "7.58e-16", 7: "-7.25e-16", 6: "-4.15e-10"},
    "G33": {8: "4.07e-16", 7: "-3.97e-4", 6: "-4.15e-4"},
    "G43": {8: "-2.60e-16", 7: "4.15e-4"},
    "G53": {8: "-9.32e-17", 7: "-4.15e-10"},
    "G63": {8: "-3.97e-4", 7: "-4.15e-4"},
}

# [000 6.8]
PHI: list[list[str]] = [
    _row("1.00", _Z, _Z, "1.00", "5.23e-5", "-5.23e-5", _Z, _Z, _Z),
    _row(_Z, "1.00", _Z, "5.23e-11", "1.00e-2", "5.23e-11", _Z, _Z, _Z),
    _row(_Z, _Z, "1.00", "5.23e-5", "-5.25e-5", "1.01e-2", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "9.90e-1", "1.05e-2", "-1.05e-2", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "1.05e-8", "1.00", "1.05e-8", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "1.05e-2", "-1.05e-2", "1.01", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "-6.90e-6", "-6.74e-9", "-6.91e-6", "1.00", _Z, _Z),
    _row(_Z, _Z, _Z, "7.11e-6", "-7.11e-6", "7.11e-6", _Z, "1.00", _Z),
    _row(_Z, _Z, _Z, "-2.68e-8", "2.70e-5", "1.41e-10", _Z, _Z, "1.00"),
]

# [000 6.9]
GAMMA: list[list[str]] = [
    _row("0.01", _Z, _Z, "4.98258e-5", "1.74e-7", "-1.74e-7", _Z, _Z, _Z),
    _row(_Z, "0.01", _Z, "1.74e-13", "5.00e-5", "1.74e-13", _Z, _Z, _Z),
    _row(_Z, _Z, "0.01", "1.74e-7", "-1.75e-7", "5.02e-2", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "9.95e-3", "5.23e-5", "-5.23e-5", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "5.23e-11", "1.00e-2", "5.23e-11", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "5.23e-5", "-5.25e-5", "1.00e-2", _Z, _Z, _Z),
    _row(_Z, _Z, _Z, "-3.45e-8", "-3.40e-11", "-3.46e-8", "0.01", _Z, _Z),
    _row(_Z, _Z, _Z, "3.56e-8", "-3.56e-8", "3.56e-8", _Z, "0.01", _Z),
    _row(_Z, _Z, _Z, "-1.34e-10", "1.35e-7", "4.70e-13", _Z, _Z, "0.01"),
]


def value(s: str) -> float:
    return float(s)


def sig_digits(s: str) -> int:
    """Significant digits of a printed number ("1.05e-6" -> 3, "0.01" -> 1, "1.000" -> 4)."""
    mant = s.lstrip("+-").split("e")[0].replace(".", "").lstrip("0")
    return max(len(mant), 1)


def matches(computed: float, s: str) -> bool:
    """True when `computed` rounds to the printed string (half a unit of its last printed digit);
    a printed 0 matches only an exact zero."""
    p = value(s)
    if p == 0.0:
        return computed == 0.0
    exp = math.floor(math.log10(abs(p)))
    ulp = 10.0 ** (exp - sig_digits(s) + 1)
    return abs(computed - p) <= 0.5 * ulp * (1 + 1e-9)


def as_floats(m: list[list[str]]) -> list[list[float]]:
    return [[value(v) for v in row] for row in m]


def as_json() -> dict[str, object]:
    """Everything transcribed, as numbers (with the printed strings kept alongside)."""
    return {
        "_note": "transcribed from [000] (printed values, not computed); *_printed keep the printed digits",
        "A": as_floats(A), "A_printed": A,
        "B": as_floats(B), "B_printed": B,
        "charpoly": [value(v) for v in CHARPOLY], "charpoly_printed": CHARPOLY,
        "poles": [[value(r), value(i)] for r, i, m, _ in POLES for _k in range(m)],
        "poles_table": [{"re": r, "im": i, "multiplicity": m, "stability": st} for r, i, m, st in POLES],
        "routh_first_column": [value(v) for v in ROUTH_FIRST_COLUMN],
        "routh_first_column_printed": ROUTH_FIRST_COLUMN,
        "G": {k: {str(p): value(c) for p, c in v.items()} for k, v in G.items()},
        "Phi": as_floats(PHI), "Phi_printed": PHI,
        "Gamma": as_floats(GAMMA), "Gamma_printed": GAMMA,
    }
