"""`adcs run --set`: the runner resolves the scenario, validates it with the sim, writes the FSW table the sim
resolves it to (fsw_table.toml), runs the sim on the resolved copy and records the overrides (stand-in sims for
the sim's answers)."""

from __future__ import annotations

import json
import stat
import tomllib
from pathlib import Path

import pytest

from adcs_harness import cli, runner
from adcs_harness import scenario as scn

pytestmark = pytest.mark.req("HAR-03")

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


def _fake_sim(tmp: Path, table: str, table_rc: int = 0) -> Path:
    """A stand-in sim node: SCENARIO --print-fsw-table prints `table` (exit table_rc instead, with a one-line
    message, when table_rc != 0); it refuses a scenario without [meta] source (the resolved scenario has one)
    and fsw.kd = "bad" with the loader's kind of message."""
    exe = tmp / f"sim_{table_rc}"
    tbl = tmp / f"{exe.name}.table"
    tbl.write_text(table)
    exe.write_text(f"""#!/bin/sh
scen="$1"; opt="$2"
[ "$opt" = --print-fsw-table ] || {{ echo "adcs_sim_node: unknown option $opt" >&2; exit 2; }}
if ! grep -q '^source = ' "$scen"; then echo "adcs_sim_node: $scen: no [meta] source" >&2; exit 9; fi
if grep -q '^kd = "bad"' "$scen"; then
  echo "adcs_sim_node: $scen: wrong type 'fsw.kd': expected a number" >&2; echo "usage: adcs_sim_node SCENARIO" >&2
  exit 2
fi
if [ "{table_rc}" != 0 ]; then echo "adcs_sim_node: $scen: cannot write the FSW table" >&2; exit {table_rc}; fi
cat "{tbl}"
""")
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    return exe


def test_resolved_scenario_with_meta_and_the_table_of_the_sim(tmp_path: Path) -> None:
    sim = _fake_sim(tmp_path, DEFAULT_TOML)
    out = tmp_path / "out"
    path = runner.prepare_scenario(sim, SHORT, out, ["fsw.kd=3"])
    assert path == (out / scn.RESOLVED_NAME).resolve()
    doc = tomllib.loads(path.read_text())
    assert doc["meta"]["source"] == str(SHORT.resolve()) and doc["meta"]["overrides"] == ["fsw.kd=3"]
    assert doc["fsw"]["kd"] == 3
    assert scn.run_record(out) == (str(SHORT.resolve()), ["fsw.kd=3"])
    assert (out / runner.FSW_TABLE).read_text() == DEFAULT_TOML
    assert sorted(p.name for p in out.iterdir()) == [runner.FSW_TABLE, scn.RESOLVED_NAME]


def test_sim_errors_stop_the_run_with_its_first_line(tmp_path: Path) -> None:
    out = tmp_path / "out"
    (out).mkdir()
    (out / runner.FSW_TABLE).write_text("stale")
    with pytest.raises(runner.RunError, match=r"^adcs_sim_node: .*: cannot write the FSW table$"):
        runner.prepare_scenario(_fake_sim(tmp_path, DEFAULT_TOML, table_rc=4), SHORT, out)
    assert not (out / runner.FSW_TABLE).exists()  # no table of an earlier run left behind
    for sub, text, message in (("g", "[table\n", "not TOML"), ("n", "[id]\nversion = 0\n", r"no \[table\]")):
        (tmp_path / sub).mkdir()
        with pytest.raises(runner.RunError, match=message):
            runner.prepare_scenario(_fake_sim(tmp_path / sub, text), SHORT, out)
        assert not (out / runner.FSW_TABLE).exists()
    # a scenario error caused by an override names the option (the sim's first line only)
    with pytest.raises(runner.RunError) as exc:
        runner.prepare_scenario(_fake_sim(tmp_path, DEFAULT_TOML), SHORT, tmp_path / "out2", ['fsw.kd="bad"'])
    assert str(exc.value).endswith("wrong type 'fsw.kd': expected a number (set by --set fsw.kd=\"bad\")")
    assert "usage" not in str(exc.value)


def test_run_with_overrides_uses_the_resolved_scenario(tmp_path: Path) -> None:
    out = tmp_path / "run"
    ovs = ["simulation.duration_s=1.5", "fsw.kd=3.0", "initial.w_BN_B_deg_s[1]=0.5"]
    res = runner.run_scenario(SHORT, out, "f64", "inproc", overrides=ovs)
    m = json.loads((out / "metrics.json").read_text())
    assert m["steps"] == 150  # the sim ran the resolved file
    assert m["overrides"] == ovs and res.metrics["overrides"] == ovs
    assert m["scenario_source"] == str(SHORT.resolve())
    assert m["scenario_file"] == str((out / scn.RESOLVED_NAME).resolve())
    table = tomllib.loads((out / runner.FSW_TABLE).read_text())
    assert table["table"]["kd"] == 3.0
    html = (out / "report.html").read_text()
    assert "fsw.kd=3.0" in html
    assert f"Resolved table {runner.FSW_TABLE}: layout 1, version 1, CRC-32 {table['id']['crc32']}" in html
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


def test_q_ref_comes_from_the_resolved_table(tmp_path: Path) -> None:
    import numpy as np

    from adcs_harness import analysis

    with pytest.raises(FileNotFoundError, match="fsw_table.toml missing") as exc:
        analysis.run_q_ref(tmp_path)
    assert "\n" not in str(exc.value)
    (tmp_path / runner.FSW_TABLE).write_text(DEFAULT_TOML.replace("0.7071067811865476, 0.7071067811865476", "0.0, 2.0"))
    np.testing.assert_array_equal(analysis.run_q_ref(tmp_path), [0.0, 0.0, 0.0, 1.0])  # normalised
    (tmp_path / runner.FSW_TABLE).write_text(DEFAULT_TOML)
    q = analysis.run_q_ref(tmp_path)
    assert q is not None and q[2] == pytest.approx(2 ** -0.5, abs=1e-16)
    with pytest.raises(ValueError, match="not a quaternion"):
        analysis.q_ref_from_table({"table": {"q_ref": [0.0, 1.0]}})
