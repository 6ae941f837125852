"""`adcs run --set`: the runner resolves the scenario, runs the sim on the resolved copy, records the overrides,
and takes the FSW table from the sim when the sim can print it (probes checked against stand-in sims)."""

from __future__ import annotations

import json
import stat
import tomllib
from pathlib import Path

import pytest

from adcs_harness import cli, runner
from adcs_harness import scenario as scn

DATA = Path(__file__).parent / "data"
SHORT = DATA / "short_pd_ekf.toml"
DEFAULT_TOML = """# FSW parameter table
[id]
layout_version = 1
version = 0
crc32 = "0x2184a185"

[table]
q_ref = [0.0, 0.0, 0.7071067811865476, 0.7071067811865476]
"""


def _fake_sim(tmp: Path, *, meta_ok: bool, table: str | None, table_rc: int = 0) -> Path:
    """A stand-in sim node: --print-fsw-config prints two entries (refusing [meta] source unless meta_ok),
    --print-fsw-table prints `table` (or is an unknown option when table is None)."""
    exe = tmp / f"sim_{int(meta_ok)}_{table is not None}_{table_rc}"
    tbl = tmp / f"{exe.name}.table"
    if table is not None:
        tbl.write_text(table)
    exe.write_text(f"""#!/bin/sh
scen="$1"; opt="$2"
if [ "{int(meta_ok)}" = 0 ] && grep -q '^source = ' "$scen"; then
  echo "adcs_sim_node: $scen: unknown key 'meta.source': not a recognised key here (line 3)" >&2; exit 2
fi
if grep -q '^kd = "bad"' "$scen"; then echo "adcs_sim_node: $scen: wrong type 'fsw.kd': expected a number" >&2; exit 2; fi
case "$opt" in
  --print-fsw-config) echo "dt_s=0.01"; echo "kd=2.5"; exit 0 ;;
  --print-fsw-table)
    if [ "{int(table is not None)}" = 0 ]; then echo "adcs_sim_node: unknown option --print-fsw-table" >&2; exit 2; fi
    if [ "{table_rc}" != 0 ]; then echo "adcs_sim_node: $scen: [fsw] table rejected" >&2; exit {table_rc}; fi
    cat "{tbl}"; exit 0 ;;
esac
exit 9
""")
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    return exe


def test_meta_written_when_the_sim_accepts_it(tmp_path: Path) -> None:
    sim = _fake_sim(tmp_path, meta_ok=True, table=DEFAULT_TOML)
    path, entries = runner.prepare_scenario(sim, SHORT, tmp_path / "out", ["fsw.kd=3"])
    assert entries == ["dt_s=0.01", "kd=2.5"]
    doc = tomllib.loads(path.read_text())
    assert doc["meta"]["source"] == str(SHORT.resolve()) and doc["meta"]["overrides"] == ["fsw.kd=3"]
    assert doc["fsw"]["kd"] == 3
    assert not (tmp_path / "out" / scn.RECORD_NAME).exists()
    assert scn.run_record(tmp_path / "out") == (str(SHORT.resolve()), ["fsw.kd=3"])
    assert runner.write_fsw_table(sim, path, tmp_path / "out") == tmp_path / "out" / runner.FSW_TABLE
    assert (tmp_path / "out" / runner.FSW_TABLE).read_text() == DEFAULT_TOML


def test_meta_left_out_and_recorded_aside_when_the_sim_refuses_it(tmp_path: Path) -> None:
    sim = _fake_sim(tmp_path, meta_ok=False, table=None)
    out = tmp_path / "out"
    for _ in range(2):  # the second run uses the cached probe result
        path, _ = runner.prepare_scenario(sim, SHORT, out, ["fsw.kd=3"])
        doc = tomllib.loads(path.read_text())
        assert "source" not in doc["meta"] and doc["fsw"]["kd"] == 3
        assert scn.run_record(out) == (str(SHORT.resolve()), ["fsw.kd=3"])
    assert runner.fsw_table_text(sim, path) is None  # unknown option: no table, no error
    (out / runner.FSW_TABLE).write_text("stale")
    assert runner.write_fsw_table(sim, path, out) is None and not (out / runner.FSW_TABLE).exists()


def test_other_sim_errors_are_not_taken_for_a_missing_option(tmp_path: Path) -> None:
    sim = _fake_sim(tmp_path, meta_ok=True, table=DEFAULT_TOML, table_rc=4)
    path, _ = runner.prepare_scenario(sim, SHORT, tmp_path / "out")
    with pytest.raises(runner.RunError, match="--print-fsw-table: .*table rejected"):
        runner.fsw_table_text(sim, path)
    (tmp_path / "g").mkdir()
    garbage = _fake_sim(tmp_path / "g", meta_ok=True, table="[table\n")
    with pytest.raises(runner.RunError, match="not TOML"):
        runner.fsw_table_text(garbage, path)
    # a scenario error caused by an override names the option
    with pytest.raises(runner.RunError, match=r"wrong type 'fsw.kd'.*\(set by --set fsw.kd=\"bad\"\)"):
        runner.prepare_scenario(sim, SHORT, tmp_path / "out2", ['fsw.kd="bad"'])


def test_run_with_overrides_uses_the_resolved_scenario(tmp_path: Path) -> None:
    out = tmp_path / "run"
    ovs = ["simulation.duration_s=1.5", "fsw.kd=3.0", "initial.w_BN_B_deg_s[1]=0.5"]
    res = runner.run_scenario(SHORT, out, "f64", "inproc", overrides=ovs)
    m = json.loads((out / "metrics.json").read_text())
    assert m["steps"] == 150  # the sim ran the resolved file
    assert m["overrides"] == ovs and res.metrics["overrides"] == ovs
    assert m["scenario_source"] == str(SHORT.resolve())
    assert m["scenario_file"] == str((out / scn.RESOLVED_NAME).resolve())
    assert "kd=3" in (out / "fsw_config.txt").read_text().split()
    assert "fsw.kd=3.0" in (out / "report.html").read_text()
    doc = tomllib.loads((out / scn.RESOLVED_NAME).read_text())
    assert doc["initial"]["w_BN_B_deg_s"] == [0.0, 0.5, 0.0]
    # `adcs report` keeps them
    assert runner.analyse(out).metrics["overrides"] == ovs


def test_cli_set_errors_exit_2_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rc = cli.main(["run", str(SHORT), "--link", "inproc", "--out", str(tmp_path / "o"), "--no-progress",
                   "--set", "actuators.wheel[7].torque_max_Nm=1e-3"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1
    assert err.startswith("adcs run: error: --set actuators.wheel[7].torque_max_Nm=1e-3: index [7] past the end")
    rc = cli.main(["run", str(SHORT), "--link", "inproc", "--out", str(tmp_path / "o"), "--no-progress",
                   "--set", "fsw.kd_typo=1.0"])
    err = capsys.readouterr().err
    assert rc == 2 and "unknown key 'fsw.kd_typo'" in err and "(set by --set fsw.kd_typo=1.0)" in err


def test_q_ref_comes_from_the_resolved_table_when_there_is_one(tmp_path: Path) -> None:
    import numpy as np

    from adcs_harness import analysis

    assert analysis.run_q_ref(tmp_path) is None
    (tmp_path / runner.FSW_TABLE).write_text(DEFAULT_TOML.replace("0.7071067811865476, 0.7071067811865476", "0.0, 2.0"))
    np.testing.assert_array_equal(analysis.run_q_ref(tmp_path), [0.0, 0.0, 0.0, 1.0])  # normalised
    (tmp_path / runner.FSW_TABLE).write_text(DEFAULT_TOML)
    q = analysis.run_q_ref(tmp_path)
    assert q is not None and q[2] == pytest.approx(2 ** -0.5, abs=1e-16)
    with pytest.raises(ValueError, match="not a quaternion"):
        analysis.q_ref_from_table({"table": {"q_ref": [0.0, 1.0]}})
