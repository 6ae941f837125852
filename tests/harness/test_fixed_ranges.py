"""Range probe (fsw/app/adcs_range_probe.c) and tools/fixed_ranges (adcs_harness.fixed_ranges).

The probe is checked on short runs: it must replay the run bit for bit, read the covariance the telemetry
carried, keep the quaternions within 1, and its hooked intermediates must obey the filter's algebra (S >= R,
1/l_jj <= 1/sqrt(min R), |L^-1 nu|^2 = NIS). The hooks must compile to nothing in the flight build. The
20-seed sweep runs on demand (tools/fixed_ranges); its result is committed in docs/fixed-point.md.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from adcs_harness import fixed_ranges as fr
from adcs_harness import fswtable, runner, telemetry
from adcs_harness.paths import repo_root

EPS = 4 * np.finfo(float).eps


def _build() -> Path | None:
    b = os.environ.get("ADCS_BUILD_DIR")
    return Path(b) if b else None


def _short_run(tmp_path: Path, scenario: str, duration_s: float) -> tuple[Path, dict]:
    log = runner.execute(repo_root() / "scenarios" / f"{scenario}.toml", tmp_path / scenario, "f64", "inproc",
                         _build(), overrides=(f"simulation.duration_s={duration_s}",))
    return log, fr.probe_log(log, _build())


def _tlm_values(tables: dict, col: str, n: int | None = None) -> np.ndarray:
    a = np.asarray(tables["ADCS_FSW_TLM"].last_per_step()[col], dtype=float)
    return a[:, :n] if n is not None else a


@pytest.mark.req("FSW-NUM-04")
def test_probe_mekf_run_reads_the_recorded_numbers(tmp_path: Path) -> None:
    log, pr = _short_run(tmp_path, "uys1_pd_mekf_gyro_2hz", 20.0)
    steps = int(round(20.0 / 0.01))
    assert pr["steps"] == steps and pr["identical"] and pr["tlm_compared"] == steps
    assert pr["p_diag_tlm_max_abs_diff"] == 0.0 and pr["signals_dropped"] == 0
    s = pr["signals"]
    for q in ("q_BN_est", "mekf.q_BN", "q_err"):
        assert 0.5 < s[q]["max_abs"] <= 1.0 + EPS, q  # one element of a unit quaternion is >= 1/2
    # the extremes of the covariance diagonal over the run equal the telemetry's (independent decoding)
    t = telemetry.read_log(log)
    p = _tlm_values(t, "P_diag", 6)
    att, rate = p[:, :3], p[:, 3:]
    assert s["mekf.P_att_diag"]["max_abs"] == att.max() and s["mekf.P_rate_diag"]["max_abs"] == rate.max()
    assert s["mekf.P_att_diag"]["min_nonzero"] == att[att > 0].min()
    assert s["mekf.P_rate_diag"]["min_nonzero"] == rate[rate > 0].min()
    nis = _tlm_values(t, "nis")
    assert s["nis"]["max_abs"] == nis.max() and s["nis"]["min_nonzero"] == nis[nis > 0].min()
    tau = np.asarray(t["ADCS_WHEEL_CMD"].last_per_step()["torque_Nm"], dtype=float)[:, :3]
    assert s["torque_wheel_Nm"]["max_abs"] == np.abs(tau).max()
    # hooked intermediates: S = H P- H^T + R >= R on the diagonal; 1/l_jj <= 1/sqrt(min eig S) <= 1/sqrt(min R);
    # NIS = |L^-1 nu|^2, so every whitened innovation element is at most sqrt(max NIS)
    r = s["mekf.R"]
    assert s["mekf.S_att_diag"]["min_nonzero"] >= r["min_nonzero"] * (1 - EPS)
    assert s["mekf.L_inv_diag"]["max_abs"] <= (1 + EPS) / math.sqrt(r["min_nonzero"])
    assert s["mekf.L_inv_nu"]["max_abs"] <= math.sqrt(s["nis"]["max_abs"]) * (1 + 1e-12)
    assert s["mekf.bias"]["samples"] == 3 * s["mekf.q_BN"]["samples"] // 4  # gyro form: the bias is walked
    # every value lands in one histogram bin, zeros counted apart
    for name, v in s.items():
        assert sum(v["log2_hist"].values()) + v["zeros"] + v["nonfinite"] == v["samples"], name


@pytest.mark.req("FSW-NUM-04")
def test_probe_ekf_robust_pid_run(tmp_path: Path) -> None:
    log, pr = _short_run(tmp_path, "uys1_robust_pid", 5.0)
    assert pr["identical"] and pr["p_diag_tlm_max_abs_diff"] == 0.0
    s = pr["signals"]
    assert s["ekf.q_BN"]["max_abs"] <= 1.0 + EPS
    p = _tlm_values(telemetry.read_log(log), "P_diag", 4)
    assert s["ekf.P_diag"]["max_abs"] == p.max() and s["ekf.P_diag"]["min_nonzero"] == p[p > 0].min()
    # S = P- + R: its diagonal is at least the smallest R of the table the run flew (R4 of [001 4.2])
    r_min = min(fswtable.load(log.parent / runner.FSW_TABLE)["table"]["ekf_R_diag"])
    assert s["ekf.S_diag"]["min_nonzero"] >= r_min
    # 1/l_jj <= 1/sqrt(min eig S) <= 1/sqrt(min R)
    assert s["ekf.L_inv_diag"]["max_abs"] <= (1 + EPS) / math.sqrt(r_min)
    # A = R S^-1 and K = I - A, 16 entries per fused sample (4 innovation elements per gated one)
    assert s["ekf.K"]["samples"] == s["ekf.I_minus_K"]["samples"] <= 4 * s["ekf.nu"]["samples"]
    assert s["ekf.K"]["samples"] > 0 and s["ekf.K"]["samples"] % 16 == 0
    for k in ("robust.Kp_term", "robust.Kd_term", "robust.eta"):
        assert s[k]["max_abs"] > 0.0, k  # the PID law ran and its products were hooked


def _compile(src: Path, out: Path, defs: tuple[str, ...] = ()) -> bytes:
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc, "no C compiler"
    inc = repo_root() / "fsw" / "inc"
    subprocess.run([cc, "-std=c99", "-O2", "-g0", "-ffp-contract=off", "-fno-math-errno", "-DADCS_REAL_F64",
                    *defs, f"-I{inc}", "-c", src.name, "-o", str(out)], cwd=src.parent, check=True)
    return out.read_bytes()


@pytest.mark.req("FSW-NUM-04")
@pytest.mark.parametrize("unit", ["adcs_ekf.c", "adcs_mekf.c", "adcs_ctrl_robust.c"])
def test_hooks_compile_to_nothing_in_flight_builds(tmp_path: Path, unit: str) -> None:
    src = repo_root() / "fsw" / "src" / unit
    text = src.read_text()
    assert "ADCS_RANGE_PROBE_NOTE(" in text
    # the same unit without the hook lines (blank lines keep every line number)
    bare = tmp_path / "bare" / unit
    bare.parent.mkdir()
    bare.write_text("\n".join("" if ("ADCS_RANGE_PROBE_NOTE(" in ln or "adcs_range_probe.h" in ln) else ln
                              for ln in text.split("\n")))
    hooked = tmp_path / "hooked" / unit
    hooked.parent.mkdir()
    shutil.copy(src, hooked)
    flight = _compile(hooked, tmp_path / "flight.o")
    assert flight == _compile(bare, tmp_path / "bare.o")
    # the check can fail: with the probe defined the hooks are real calls
    assert _compile(hooked, tmp_path / "probe.o", ("-DADCS_RANGE_PROBE",)) != flight


def _probe(scenario: str, seed: int, signals: dict) -> dict:
    return {"scenario": scenario, "seed": seed, "steps": 10, "signals": signals}


def _sig(cls: str, mx: float | None, mn: float | None, hist: dict[str, int], zeros: int = 0) -> dict:
    return {"class": cls, "samples": sum(hist.values()) + zeros, "zeros": zeros, "nonfinite": 0, "max_abs": mx,
            "min_nonzero": mn, "log2_hist": hist}


@pytest.mark.req("HAR-08")
def test_merge_and_describe_by_the_stated_rules() -> None:
    a = _probe("s1", 1, {"h": _sig("torque", 0.03, 1e-4, {"-6": 3, "-14": 1}, zeros=2),
                         "q_err": _sig("unit", 1.0, 1e-3, {"-1": 4, "-10": 1}),
                         "P_diag": _sig("cov", 1e-5, 1e-12, {"-17": 1, "-40": 1})})
    b = _probe("s2", 7, {"h": _sig("torque", 0.02, 2e-5, {"-6": 2, "-16": 1}),
                         "q_err": _sig("unit", 0.9, 5e-4, {"-1": 1, "-11": 1}),
                         "P_diag": _sig("cov", 2e-5, 3e-12, {"-16": 1, "-39": 1}),
                         "z": _sig("rate", None, None, {}, zeros=5)})
    m = fr.raw([a, b])
    assert m["runs"] == 2 and m["scenarios"] == ["s1", "s2"] and m["seeds"] == [1, 7] and m["steps"] == 20
    h = m["signals"]["h"]
    assert (h["max_abs"], h["min_nonzero"], h["samples"], h["zeros"]) == (0.03, 2e-5, 9, 2)
    assert h["log2_hist"] == {"-6": 5, "-14": 1, "-16": 1}
    ev = fr.evidence(m)
    r = ev["signals"]["h"]
    # 0.03 = 2^-5.06: two bits of headroom -> 2^-3 range, Q(-3).34, LSB 2^-34; today Q23.40
    assert r["proposed_q31"] == "Q(-3).34" and r["proposed_resolution"] == 2.0 ** -34
    assert r["headroom_bits"] == pytest.approx(23 - math.log2(0.03))
    assert r["resolution_bits"] == pytest.approx(math.log2(2e-5) + 40)
    assert r["quantile_magnitude"] == 2.0 ** -16  # the lowest bin holds the first 1 % of the 7 magnitudes
    assert r["proposed_bits_at_quantile"] == pytest.approx(34 - 16) and r["fits_q31"]
    assert ev["signals"]["q_err"]["proposed_q31"] == "Q1.30"  # a normalised quaternion element: bound 1, not measured
    p = ev["signals"]["P_diag"]
    assert p["format"].startswith("Q(-1).64") and p["headroom_bits"] == pytest.approx(-1 - math.log2(2e-5))
    assert p["proposed_q31"] == "Q(-13).44"  # 2e-5 = 2^-15.6 -> ceil -15, + 2 bits of headroom
    assert p["dynamic_range_bits"] == pytest.approx(math.log2(2e-5) + 40) and not p["fits_q31"]  # 24 + 8 > 31
    assert p["sqrt_dynamic_range_bits"] == pytest.approx(p["dynamic_range_bits"] / 2) and p["sqrt_fits_q31"]
    assert "sqrt_fits_q31" not in r  # only the variances of the covariance class
    assert "sqrt_fits_q31" not in fr.describe("P_offdiag", m["signals"]["P_diag"])
    assert ev["signals"]["z"]["proposed_q31"] is None and ev["signals"]["z"]["fits_q31"] is None
    with pytest.raises(fr.ProbeError, match="class"):
        fr.raw([a, _probe("s3", 2, {"h": _sig("rate", 1.0, 1.0, {"0": 1})})])


@pytest.mark.req("HAR-08")
def test_doc_table_is_replaced_between_the_markers(tmp_path: Path) -> None:
    doc = tmp_path / "d.md"
    doc.write_text(f"intro\n{fr.BEGIN_MARKER}\nold table\n{fr.END_MARKER}\nafter\n")
    fr.update_doc(doc, "| new |\n")
    assert doc.read_text() == f"intro\n{fr.BEGIN_MARKER}\n| new |\n{fr.END_MARKER}\nafter\n"
    doc.write_text("no markers\n")
    with pytest.raises(fr.ProbeError, match="markers"):
        fr.update_doc(doc, "| new |\n")
    real = (repo_root() / "docs" / "fixed-point.md").read_text()
    assert real.count(fr.BEGIN_MARKER) == 1 and real.count(fr.END_MARKER) == 1
