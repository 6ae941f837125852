"""The scenario loader and the flight core agree on the [fsw] keys: every key the FSW app's key=value
configuration (adcs_app_config_set) knows is accepted by the loader and applied by the app (else the sim node
exits 4), and a bad key or value is refused with its name. The loader's keys are the FSW table registry's
(docs/table-reference.md); the registry keys the app does not know yet (ekf_*_diag, robust_pd_b1,
robust_pd_ki, wheel_limit, q_unit_tol, w_meas_max_deg_s, h_meas_max_Nms, table_scrub_bytes) reach the core
when the app takes the resolved table image instead of entries. The spacecraft model left [fsw] (J_diag,
torque_max_Nm, h_max_Nms): the loader refuses those keys and says where the model is now."""

from __future__ import annotations

import subprocess
from pathlib import Path

from conftest import DATA, exe

# wheel_disabled = 0 leaves the y and z wheels: a table for a 3-axis law would be refused (the enabled wheels
# must span what the pointing law torques), so the law is the underactuated one about x.
EVERY_KEY = """
[fsw]
estimator = "ekf"
controller = "underactuated"
kp = 1.0
kd = 2.5
q_ref = [0.0, 0.0, 0.0, 1.0]
w_ref_deg_s = [0.0, 0.0, 0.0]
ekf_gate_nis = 18.47
ekf_max_rejects = 10
st_outage_s = 2.0
ua_law = "cnbq"
ua_axis = "x"
ua_a = [0.04, 0.04, 0.04, 0.04]
ua_k = 0.4
ua_g = 1.2
ua_kD = 0.5
ua_K = 10.0
ua_hybrid_eps = 1.0e-4
ua_saturate = true
robust_pd_Kp1 = [1.8721e6, -0.1969e6]
robust_pd_Kd1 = [1.8261e6, 1.0435e6]
robust_pd_kp2 = 1.3787e6
robust_pd_b2 = 16.1222
robust_pid_Kp1 = [1.1004e9, -0.0968e9]
robust_pid_Kd1 = [1.3318e9, 0.8636e9]
robust_pid_kp2 = 8.6713e8
robust_pid_b1 = 19.2771
robust_pid_b2 = 265.8488
robust_pid_ki = 13324.0
fdir_enabled = true
fdir_threshold_Nm = 1.0e-3
fdir_filter_s = 0.1
fdir_persist_s = 0.5
wheel_disabled = 2
rd_enter_deg_s = 20.0
rd_exit_deg_s = 2.0
rd_dwell_s = 5.0
rd_gain = 0.5
st_fallback_s = 30.0
mode_min_dwell_s = 5.0
gyro = true
mekf_torque_noise_Nm = 7.0e-6
mekf_att_noise_deg = [0.002, 0.002, 0.02]
mekf_rate_noise_deg_s = [0.03, 0.03, 0.3]
mekf_gate_nis = 22.46
mekf_max_rejects = 10
mekf_gyro_arw_deg_rt_h = 0.15
mekf_gyro_rrw_deg_h_rt_h = 0.5
mekf_gyro_bias_sigma_deg_h = 20.0
"""

GYRO = "[sensors.gyro]\nenabled = true\narw_deg_rt_h = 0.15\n\n"


def _scenario(tmp_path: Path, fsw_table: str) -> Path:
    base = (DATA / "short_pd_ekf.toml").read_text()
    base = base[: base.index("[fsw]")].replace("duration_s = 5.0", "duration_s = 0.1")
    path = tmp_path / "s.toml"
    gyro = GYRO if "gyro = true" in fsw_table else ""  # the FSW then waits for ADCS_GYRO: the sim needs one
    path.write_text(base + gyro + fsw_table)
    return path


def test_every_fsw_key_is_accepted_by_the_core(build: Path, tmp_path: Path) -> None:
    """REQ LINK-06"""
    scen = _scenario(tmp_path, EVERY_KEY)
    sim = exe(build, "sim", "f64")
    cfg = subprocess.run([str(sim), str(scen), "--print-fsw-config"], capture_output=True, text=True, check=True)
    keys = {ln.split("=", 1)[0] for ln in cfg.stdout.split()}
    declared = {ln.split("=")[0].strip() for ln in EVERY_KEY.splitlines() if "=" in ln}
    assert declared | {"dt_s"} == keys
    r = subprocess.run([str(sim), str(scen), "--link", "inproc"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_out_of_range_table_names_the_entry(build: Path, tmp_path: Path) -> None:
    """REQ LINK-06: a value the loader accepts but the core's table validation refuses is named."""
    table = EVERY_KEY.replace("robust_pd_Kd1 = [1.8261e6, 1.0435e6]", "robust_pd_Kd1 = [1.0, 5.0]")
    r = subprocess.run([str(exe(build, "sim", "f64")), str(_scenario(tmp_path, table)), "--link", "inproc"],
                       capture_output=True, text=True)
    assert r.returncode == 4
    assert "robust_pd_Kd1=1,5" in r.stderr and "out of range" in r.stderr, r.stderr


def test_unknown_key_and_bad_value_name_the_key(build: Path, tmp_path: Path) -> None:
    """REQ LINK-06"""
    sim = exe(build, "sim", "f64")
    for table, key in (('[fsw]\nestimatr = "ekf"\n', "estimatr"), ('[fsw]\nestimator = "none"\n', "estimator"),
                       ("[fsw]\nkp = -1.0\n", "kp"), ("[fsw]\nJ_diag = [1.0, 1.0, 1.0]\n", "spacecraft.inertia_kg_m2"),
                       ("[fsw]\ntorque_max_Nm = 2.0e-3\n", "[[actuators.wheel]]"),
                       ("[fsw]\nh_max_Nms = 30.0e-3\n", "[[actuators.wheel]]")):
        r = subprocess.run([str(sim), str(_scenario(tmp_path, table)), "--print-fsw-config"],
                           capture_output=True, text=True)
        assert r.returncode == 2, table
        assert key in r.stderr and "s.toml" in r.stderr, r.stderr


def test_mekf_estimator_and_gyro_flag(build: Path, tmp_path: Path) -> None:
    """REQ LINK-06: estimator = "mekf" with the gyro runs (ADCS_GYRO in the log after ADCS_STAR_TRACKER);
    fsw.gyro = true without a simulated gyro is refused by the loader, naming the key."""
    sim = exe(build, "sim", "f64")
    scen = _scenario(tmp_path, EVERY_KEY.replace('estimator = "ekf"', 'estimator = "mekf"'))
    log = tmp_path / "run.lcmlog"
    r = subprocess.run([str(sim), str(scen), "--link", "inproc", "--log", str(log)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    import lcm  # noqa: PLC0415

    channels = [ev.channel for ev in lcm.EventLog(str(log), "r")]
    assert channels[:6] == ["ADCS_TRUTH", "ADCS_WHEEL_TACH", "ADCS_STAR_TRACKER", "ADCS_GYRO", "ADCS_FSW_TLM",
                            "ADCS_WHEEL_CMD"]
    bad = tmp_path / "bad.toml"
    bad.write_text(scen.read_text().replace(GYRO, ""))
    r = subprocess.run([str(sim), str(bad), "--print-fsw-config"], capture_output=True, text=True)
    assert r.returncode == 2 and "fsw.gyro" in r.stderr, r.stderr
