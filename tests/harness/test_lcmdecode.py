"""The vectorised decoder reads what lcm-gen's encoder writes, for every type, and refuses what it should."""

from __future__ import annotations

import numpy as np
import pytest

from adcs_harness import lcmdecode, lcmtypes


def _filled(cls: type, k: int):  # type: ignore[no-untyped-def]
    """A message of cls with every field set to values that depend on the field and on k."""
    msg = cls()
    for i, name in enumerate(cls.__slots__):
        v = getattr(msg, name)
        if isinstance(v, float):
            setattr(msg, name, -1.5 * k + 0.25 * i)
        elif isinstance(v, int):
            setattr(msg, name, (k + i) % 100 - 50)
        else:  # fixed-size array
            first = v[0]
            setattr(msg, name, [(-0.5 * k + j) if isinstance(first, float) else (k + j) % 100 - 50
                                for j in range(len(v))])
    return msg


@pytest.mark.parametrize("type_name", lcmtypes.TYPE_NAMES)
def test_every_type_decodes_as_lcm_gen_encodes(type_name: str) -> None:
    cls = getattr(lcmtypes.load(), type_name)
    msgs = [_filled(cls, k) for k in range(5)]
    cols = lcmdecode.decode(type_name, [m.encode() for m in msgs], lcmtypes.fingerprint(cls))
    assert list(cols) == list(cls.__slots__)
    for name in cls.__slots__:
        expect = np.asarray([getattr(m, name) for m in msgs])
        assert np.array_equal(cols[name], expect), name
        assert cols[name].dtype == (np.float64 if expect.dtype.kind == "f" else np.int64)


def test_wrong_size_and_wrong_fingerprint_are_refused() -> None:
    adcs = lcmtypes.load()
    good = _filled(adcs.wheel_cmd_t, 1).encode()
    fp = lcmtypes.fingerprint(adcs.wheel_cmd_t)
    with pytest.raises(ValueError, match="message 1 of wheel_cmd_t: .* bytes"):
        lcmdecode.decode("wheel_cmd_t", [good, good[:-1]], fp)
    other = bytes(8) + good[8:]  # same length, another fingerprint
    with pytest.raises(ValueError, match="message 0 of wheel_cmd_t: fingerprint"):
        lcmdecode.decode("wheel_cmd_t", [other, good], fp)
