"""The vectorised decoder reads what lcm-gen's encoder writes, for every type, and refuses what it should."""

from __future__ import annotations

import numpy as np
import pytest

from adcs_harness import lcmdecode, lcmtypes

pytestmark = pytest.mark.req("LCM-03")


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


def _write_log(path, events):  # type: ignore[no-untyped-def]
    import lcm

    log = lcm.EventLog(str(path), "w", overwrite=True)
    for ch, data in events:
        log.write_event(0, ch, data)
    log.close()


def _slow_read(path):  # type: ignore[no-untyped-def]
    """The reference: lcm.EventLog event by event, each message decoded by lcm-gen's Python decoder."""
    import lcm

    adcs = lcmtypes.load()
    rows: dict = {}
    for ev in lcm.EventLog(str(path), "r"):
        tn = lcmtypes.CHANNELS.get(ev.channel)
        if tn is None:
            continue
        msg = getattr(adcs, tn).decode(ev.data)
        cols = rows.setdefault(ev.channel, {f: [] for f in type(msg).__slots__})
        for f in type(msg).__slots__:
            cols[f].append(getattr(msg, f))
    return {ch: {f: np.asarray(v) for f, v in c.items()} for ch, c in rows.items()}


def test_read_log_equals_lcm_event_by_event(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The log reader (vectorised over the events, or event by event when a payload holds the sync word) gives the
    tables LCM's own reader and decoders give, for every channel, including a foreign one it skips."""
    from adcs_harness import telemetry

    adcs = lcmtypes.load()
    events = []
    for k in range(40):
        for name, ch in (("wheel_cmd_t", "ADCS_WHEEL_CMD"), ("star_tracker_t", "ADCS_STAR_TRACKER")):
            events.append((ch, _filled(getattr(adcs, name), k).encode()))
        events.append(("SOMETHING_ELSE", bytes([k % 7]) * (k + 1)))  # foreign, of varying size
    plain = tmp_path / "plain.lcmlog"
    _write_log(plain, events)
    sync = tmp_path / "sync.lcmlog"  # a payload that contains the sync word: the vectorised path must refuse it
    _write_log(sync, events + [("SOMETHING_ELSE", b"\xed\xa1\xda\x01" * 4)])
    fixed = tmp_path / "fixed.lcmlog"  # the contract's channels only, one length each: the vectorised path
    _write_log(fixed, [e for e in events if e[0] != "SOMETHING_ELSE"])
    for path, fast in ((fixed, True), (plain, False), (sync, False)):
        # foreign payloads of varying size: the vectorised path declines (one length per channel), and so it does
        # for a sync word inside a payload; the event-by-event path then reads both
        assert (telemetry._events_vectorised(path.read_bytes()) is not None) is fast
        got, want = telemetry.read_log(path), _slow_read(path)
        assert set(got) == set(want) == {"ADCS_WHEEL_CMD", "ADCS_STAR_TRACKER"}, path.name
        for ch in want:
            for f, v in want[ch].items():
                assert np.array_equal(got[ch][f], v), (path.name, ch, f)


def test_truncated_or_corrupt_log_is_refused(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from adcs_harness import telemetry

    adcs = lcmtypes.load()
    path = tmp_path / "a.lcmlog"
    _write_log(path, [("ADCS_WHEEL_CMD", _filled(adcs.wheel_cmd_t, k).encode()) for k in range(5)])
    data = path.read_bytes()
    (tmp_path / "cut.lcmlog").write_bytes(data[:-7])
    with pytest.raises(telemetry.LogError, match="truncated"):
        telemetry.read_log(tmp_path / "cut.lcmlog")
    (tmp_path / "junk.lcmlog").write_bytes(data + b"\x00" * 40)
    with pytest.raises(telemetry.LogError, match="sync word|not an LCM log"):
        telemetry.read_log(tmp_path / "junk.lcmlog")
