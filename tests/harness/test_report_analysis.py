"""Run analysis and report pieces on synthetic data: the windowed NEES/NIS band, torque at the limit, the
mode/fault timeline, the telemetry constant names, the self-contained page and the run provenance."""

from __future__ import annotations

import base64
import hashlib
import json
import math
import re
import struct
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import chi2

from adcs_harness import analysis, report
from adcs_harness.evidence import provenance
from adcs_harness.paths import repo_root


def _series(n: int, nw: int = 3, **over: object) -> analysis.RunSeries:
    ident = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    fields: dict[str, object] = dict(
        t_s=np.arange(n) * 0.01, q_true=ident, w_true=np.zeros((n, 3)), h_wheel=np.zeros((n, nw)),
        q_est=ident.copy(), P_diag=np.full((n, 9), 1e-6), n_state=6, torque_wheel=np.zeros((n, nw)),
        wheel_speed=np.zeros((n, nw)), fault_flags=np.zeros(n, dtype=np.int64), mode=np.full(n, 2),
        q_ref=np.array([0.0, 0.0, 0.0, 1.0]), est_initialized=np.ones(n, dtype=np.int64),
        mode_transition_count=np.zeros(n, dtype=np.int64), nis=np.full(n, np.nan),
        nis_dof=np.zeros(n, dtype=np.int64), torque_max_Nm=np.full(nw, 2e-3),
        mode_reason=np.full(n, 1))
    fields.update(over)
    return analysis.RunSeries(**fields)  # type: ignore[arg-type]


@pytest.mark.req("HAR-02")
def test_window_band_is_the_chi_square_of_the_summed_dof_and_holds_95_percent() -> None:
    k, nwin, dof = 100, 400, 3
    rng = np.random.default_rng(11)
    v = rng.chisquare(dof, size=k * nwin + 37)  # a partial last window is dropped
    t = np.arange(v.size) * 0.1
    w = analysis.windowed(t, v, dof, k)
    assert w.mean.shape == (nwin,) and w.samples == k
    np.testing.assert_allclose(w.mean, v[: k * nwin].reshape(nwin, k).mean(axis=1), rtol=0, atol=0)
    np.testing.assert_allclose(w.t_s, t[k - 1: k * nwin: k])
    # the mean of K chi2(3) samples is chi2(3K)/K: band [ppf(0.025, 300), ppf(0.975, 300)] / 100
    assert w.lo[0] == pytest.approx(chi2.ppf(0.025, 300) / 100, rel=1e-12)
    assert w.hi[0] == pytest.approx(chi2.ppf(0.975, 300) / 100, rel=1e-12)
    # independent samples: about 95 % of the windows inside (3 sigma of a binomial over 400 windows)
    sigma = math.sqrt(0.95 * 0.05 / nwin)
    assert abs(w.inside_fraction - 0.95) < 3 * sigma
    # a filter twice too confident (every value doubled) fails the windowed check almost always
    assert analysis.windowed(t, 2 * v, dof, k).inside_fraction < 0.05
    # invalid samples (dof 0 or NaN) are left out, not counted as zeros
    dd = np.full(v.size, dof)
    dd[::2] = 0
    vv = v.copy()
    vv[1::4] = np.nan
    w2 = analysis.windowed(t, vv, dd, k)
    valid = vv[(dd > 0) & np.isfinite(vv)]
    assert w2.mean.size == valid.size // k
    assert w2.mean[0] == pytest.approx(valid[:k].mean(), rel=1e-15)
    empty = analysis.windowed(t[:5], v[:5], dof, k)
    assert empty.mean.size == 0 and math.isnan(empty.inside_fraction)


@pytest.mark.req("HAR-02")
def test_torque_at_limit_counts_steps_with_a_command_at_its_limit() -> None:
    u = 2e-3
    tw = np.zeros((8, 3))
    tw[0, 0] = u                    # at the limit
    tw[1, 1] = -u                   # at the negative limit
    tw[2, 2] = u * (1 - 1e-7)       # within the relative margin 1e-6: at the limit (f32 rounding of the clip)
    tw[3, 0] = u * (1 - 1e-5)       # below the margin: not at the limit
    tw[4, :] = u                    # all three at once: one step
    tw[5, 0] = 0.5 * u
    s = _series(8, torque_wheel=tw, fault_flags=np.array([16, 0, 0, 0, 16, 16, 0, 0]))
    m = analysis.compute(s)
    assert m["torque_at_limit_fraction"] == pytest.approx(4 / 8)  # steps 0, 1, 2, 4
    assert m["torque_at_limit_fraction_per_wheel"] == pytest.approx([2 / 8, 2 / 8, 2 / 8])
    assert m["torque_clip_flag_fraction"] == pytest.approx(3 / 8)  # the FAULT_TORQUE_SAT flag, counted apart
    assert "torque_saturation_fraction" not in m
    # a log without the table's limits: no number made up
    m2 = analysis.compute(_series(8, torque_wheel=tw, torque_max_Nm=np.full(3, np.nan)))
    assert math.isnan(m2["torque_at_limit_fraction"]) and m2["torque_at_limit_fraction_per_wheel"] == []


@pytest.mark.req("HAR-02")
def test_events_list_mode_transitions_with_reasons_and_fault_edges() -> None:
    mode = np.array([0, 0, 2, 2, 2, 3, 3])
    reason = np.array([0, 0, 1, 1, 1, 5, 5])
    flags = np.array([0, 0, 0, 16, 16 | 8, 8, 8])
    ev = analysis.events(_series(7, mode=mode, mode_reason=reason, fault_flags=flags))
    got = [(round(e.t_s, 2), e.kind, e.what, e.detail) for e in ev]
    assert got == [
        (0.0, "mode", "STANDBY (at the first step)", "REASON_INIT"),
        (0.02, "mode", "POINTING (from STANDBY)", "REASON_EST_READY"),
        (0.03, "fault", "raised: TORQUE_SAT", "cleared: -"),
        (0.04, "fault", "raised: WHEEL_FAILED", "cleared: -"),
        (0.05, "mode", "UNDERACTUATED (from POINTING)", "REASON_WHEEL_FAILED"),
        (0.05, "fault", "raised: -", "cleared: TORQUE_SAT"),
    ]


@pytest.mark.req("HAR-02")
def test_constant_names_match_the_telemetry_message() -> None:
    text = (repo_root() / "lcmtypes" / "fsw_telemetry_t.lcm").read_text()
    consts = {m.group(2): int(m.group(3)) for m in
              re.finditer(r"const\s+int(8|32)_t\s+(\w+)\s*=\s*(-?\d+);", text)}

    def table(prefix: str) -> dict[int, str]:
        return {v: k[len(prefix):] for k, v in consts.items() if k.startswith(prefix)}

    assert analysis.MODE_NAMES == table("MODE_")
    assert analysis.REASON_NAMES == table("REASON_")
    assert analysis.FAULT_NAMES == table("FAULT_")


def _png(path: Path, w: int = 3, h: int = 2) -> bytes:
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    raw = b"".join(b"\x00" + b"\xff\x00\x00" * w for _ in range(h))
    data = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    path.write_bytes(data)
    return data


@pytest.mark.req("HAR-15")
def test_page_embeds_its_figures_and_escapes_text(tmp_path: Path) -> None:
    data = _png(tmp_path / "fig.png")
    sec = report.Section("A <b>title</b>", text="x < y & <script>alert(1)</script>",
                         rows=[("ok", True), ("bad", False), ("t", math.inf)], figures=["fig.png"])
    page = report.write_html(tmp_path / "r.html", "T", [sec], [("git revision", "abc")]).read_text()
    uri = re.search(r'<img src="data:image/png;base64,([^"]+)" alt="fig.png">', page)
    assert uri is not None and base64.b64decode(uri.group(1)) == data
    assert "<script>" not in page and "&lt;script&gt;" in page and "A &lt;b&gt;title&lt;/b&gt;" in page
    assert '<td class="pass">True</td>' in page and '<td class="fail">False</td>' in page
    assert "not settled" in page and 'id="provenance"' in page and 'id="git-revision">abc<' in page
    (tmp_path / "gone.png").write_bytes(b"not a png")
    with pytest.raises(ValueError, match="gone.png: not a PNG"):
        report.write_html(tmp_path / "r2.html", "T", [report.Section("s", figures=["gone.png"])])
    with pytest.raises(FileNotFoundError):
        report.write_html(tmp_path / "r3.html", "T", [report.Section("s", figures=["missing.png"])])


@pytest.mark.req("HAR-15")
def test_run_provenance_names_revision_build_hashes_and_crc(tmp_path: Path) -> None:
    build = tmp_path / "build"
    (build / "CMakeFiles" / "3.25.1").mkdir(parents=True)
    (build / "CMakeCache.txt").write_text("CMAKE_BUILD_TYPE:STRING=RelWithDebInfo\n"
                                          "CMAKE_C_COMPILER:FILEPATH=/usr/bin/clang-19\n")
    (build / "CMakeFiles" / "3.25.1" / "CMakeCCompiler.cmake").write_text(
        'set(CMAKE_C_COMPILER "/usr/bin/clang-19")\nset(CMAKE_C_COMPILER_ID "Clang")\n'
        'set(CMAKE_C_COMPILER_VERSION "19.1.7")\n')
    assert provenance.build_tree(build) == {"build_dir": str(build), "build_type": "RelWithDebInfo",
                                            "c_compiler": "/usr/bin/clang-19", "c_compiler_id": "Clang",
                                            "c_compiler_version": "19.1.7"}
    run = tmp_path / "run"
    run.mkdir()
    (run / "fsw_table.toml").write_text('[id]\nlayout_version = 1\nversion = 7\ncrc32 = "0x2184a185"\n\n'
                                        "[table]\ndt_s = 0.01\n")
    (run / "scenario.resolved.toml").write_text("[meta]\nname = 'x'\n")
    src = tmp_path / "src.toml"
    src.write_text("[meta]\nname = 'src'\n")
    rows = dict(report.run_provenance(run, {"variant": "f32", "link": "pil", "pil_target": "m3",
                                            "scenario_source": str(src)}, build))
    head = subprocess.run(["git", "-C", str(repo_root()), "rev-parse", "HEAD"], capture_output=True, text=True,
                          check=True).stdout.strip()
    assert rows["git revision"] == head
    assert rows["working tree"] == "clean" or rows["working tree"].startswith("dirty: ")
    assert rows["build type (CMAKE_BUILD_TYPE)"] == "RelWithDebInfo"
    assert rows["C compiler"] == "Clang 19.1.7 (/usr/bin/clang-19)"
    assert rows["variant"] == "f32" and rows["link"] == "pil (target m3)"
    assert rows["scenario"] == f"{src} sha256 {hashlib.sha256(src.read_bytes()).hexdigest()}"
    assert rows["resolved scenario"].endswith(hashlib.sha256((run / "scenario.resolved.toml").read_bytes()).hexdigest())
    assert rows["FSW table CRC-32"] == "0x2184a185 (layout 1, version 7)"
    assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\+00:00", rows["date (UTC)"])
    from adcs_harness import __version__
    assert rows["harness version"] == __version__


@pytest.mark.req("HAR-15")
def test_provenance_is_kept_for_the_same_run_and_taken_anew_for_another(tmp_path: Path) -> None:
    run = tmp_path / "run"
    run.mkdir()
    first = report._kept_provenance(run, {"run_id": 5, "variant": "f64", "link": "inproc"}, tmp_path)
    doc = json.loads((run / report.PROVENANCE).read_text())
    doc["rows"][0][1] = "recorded-at-run-time"
    (run / report.PROVENANCE).write_text(json.dumps(doc))
    again = report._kept_provenance(run, {"run_id": 5, "variant": "f64", "link": "inproc"}, tmp_path)
    assert again[0] == ("git revision", "recorded-at-run-time") and again[1:] == [tuple(r) for r in first[1:]]
    other = report._kept_provenance(run, {"run_id": 6, "variant": "f32", "link": "inproc"}, tmp_path)
    assert other[0] == first[0] and dict(other)["variant"] == "f32"


@pytest.mark.req("HAR-02")
def test_every_figure_has_a_title_labelled_axes_with_units_and_a_legend(tmp_path: Path,
                                                                         monkeypatch: pytest.MonkeyPatch) -> None:
    from matplotlib.figure import Figure

    n = 600
    rng = np.random.default_rng(3)
    q_est = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    q_est[:, 0] = 1e-4 * rng.normal(size=n)
    q_est /= np.linalg.norm(q_est, axis=1, keepdims=True)
    s = _series(n, q_est=q_est, nis=rng.chisquare(6, size=n), nis_dof=np.full(n, 6),
                torque_wheel=2e-3 * np.clip(rng.normal(size=(n, 3)), -1, 1),
                fault_flags=np.where(np.arange(n) > 300, 16, 0), mode=np.where(np.arange(n) > 100, 2, 0))
    seen: dict[str, list[str]] = {}
    original = Figure.savefig

    def checked(fig: Figure, fname: object, *a: object, **kw: object) -> None:
        name = Path(str(fname)).name
        problems = []
        if not (fig._suptitle is not None and fig._suptitle.get_text()):  # noqa: SLF001
            problems.append("no title")
        for ax in fig.axes:
            if not re.search(r"\[.+\]", ax.get_ylabel()):
                problems.append(f"y label without unit: {ax.get_ylabel()!r}")
            if ax.get_legend() is None:
                problems.append(f"no legend on {ax.get_ylabel()!r}")
        bottom = fig.axes[-1]
        if not re.search(r"\[.+\]", bottom.get_xlabel()):
            problems.append(f"x label without unit: {bottom.get_xlabel()!r}")
        seen[name] = problems
        original(fig, fname, *a, **kw)

    monkeypatch.setattr(Figure, "savefig", checked)
    names = analysis.plot(s, tmp_path)
    assert sorted(names) == sorted(seen) == sorted(["attitude_error.png", "body_rate.png", "wheels.png",
                                                    "estimate_error.png", "consistency.png", "modes.png"])
    assert {k: v for k, v in seen.items() if v} == {}
    assert all((tmp_path / f).stat().st_size > 5000 for f in names)
