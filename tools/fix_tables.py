#!/usr/bin/env python3
"""Constants of the fixed-point sin/cos/atan2 kernels (fsw/src/adcs_real_fix.c), from exact integer arithmetic.

No floating point and no external package: pi from Machin's formula and atan(j/16) from its Taylor series, both
in 256-bit fixed point, the Taylor coefficients 1/n! and 1/n as exact rationals; every constant is rounded to
nearest once, at the end. Prints the C initialisers; --check FILE verifies that FILE holds exactly these values.

    tools/fix_tables.py [--check fsw/src/adcs_real_fix.c]
"""
from __future__ import annotations

import argparse
import math
import pathlib
import re
import sys

W = 256  # working fraction bits
ONE = 1 << W


def atan_inv(n: int) -> int:
    """atan(1/n) * 2^W for an integer n >= 2 (Taylor series, truncation error < 2^-W per term)."""
    total, term, k, sign = 0, ONE // n, 1, 1
    n2 = n * n
    while term:
        total += sign * (term // k)
        term //= n2
        k += 2
        sign = -sign
    return total


PI = 4 * (4 * atan_inv(5) - atan_inv(239))  # Machin: pi/4 = 4 atan(1/5) - atan(1/239)


def atan_frac(p: int, q: int) -> int:
    """atan(p/q) * 2^W for 0 <= p <= q; atan(1) = pi/4 exactly."""
    if p == q:
        return PI // 4
    total, k, sign = 0, 1, 1
    num = (ONE * p) // q  # (p/q)^k
    r2n, r2d = p * p, q * q
    while num:
        total += sign * (num // k)
        num = (num * r2n) // r2d
        k += 2
        sign = -sign
    return total


def rnd(v: int, frac: int) -> int:
    """v / 2^W rounded to nearest at frac fraction bits."""
    return (v + (1 << (W - frac - 1))) >> (W - frac)


def rat(num: int, den: int, frac: int) -> int:
    """num / den rounded to nearest at frac fraction bits (exact rational)."""
    return (2 * num * (1 << frac) + den) // (2 * den)


def constants() -> dict[str, list[int] | int]:
    c: dict[str, list[int] | int] = {}
    c["FIX_PI_Q61"] = rnd(PI, 61)
    c["FIX_HALF_PI_Q61"] = rnd(PI // 2, 61)
    c["FIX_QUARTER_PI_Q61"] = rnd(PI // 4, 61)
    c["FIX_TWO_PI_Q40"] = rnd(2 * PI, 40)
    c["FIX_TWO_PI_Q61_RESID"] = rnd(2 * PI, 61) - (c["FIX_TWO_PI_Q40"] << 21)
    c["FIX_PI_Q40"] = rnd(PI, 40)
    # floor(2^42 / (2 pi 2^8)): turns from the high word of |x| (units of 2^-8 rad); an under-estimate
    c["FIX_INV_TWO_PI_Q42"] = (ONE << 34) // (2 * PI)
    c["fix_sin_q64"] = [rat(1, math.factorial(n), 64) for n in (3, 5, 7, 9, 11, 13)]
    c["fix_cos_q64"] = [rat(1, math.factorial(n), 64) for n in (2, 4, 6, 8, 10, 12, 14)]
    c["fix_atan_odd_q64"] = [rat(1, n, 64) for n in (3, 5, 7)]
    c["fix_atan16_q61"] = [rnd(atan_frac(j, 16), 61) for j in range(17)]
    return c


def c_text(c: dict[str, list[int] | int]) -> str:
    out = []
    for k, v in c.items():
        if isinstance(v, list):
            out.append(f"{k}[{len(v)}] = {{{', '.join(str(x) for x in v)}}}")
        else:
            out.append(f"#define {k} {v}")
    return "\n".join(out)


def check(path: pathlib.Path, c: dict[str, list[int] | int]) -> list[str]:
    src = path.read_text()
    bad = []
    for k, v in c.items():
        if isinstance(v, list):
            m = re.search(rf"{k}\[[A-Z0-9_]+\]\s*=\s*\{{([^}}]*)\}}", src)
            got = [int(re.sub(r"u?ll?$|u$", "", x.strip(), flags=re.I)) for x in m.group(1).split(",")] if m else None
        else:
            m = re.search(rf"#define {k} \(?\(?(?:u?int64_t\))?(\d+)", src)
            got = int(m.group(1)) if m else None
        if got != v:
            bad.append(f"{k}: file {got}, computed {v}")
    return bad


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", type=pathlib.Path)
    args = ap.parse_args()
    c = constants()
    if args.check:
        bad = check(args.check, c)
        for b in bad:
            print(f"[fix_tables] MISMATCH {b}")
        print(f"[fix_tables] {args.check}: {len(c)} constants, {len(bad)} different")
        return 1 if bad else 0
    print(c_text(c))
    return 0


if __name__ == "__main__":
    sys.exit(main())
