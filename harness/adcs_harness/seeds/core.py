"""``adcs seeds``: run every simulation of [001] chapter 4, compare with the printed numbers, write the report.

Outputs in DIR: seeds.json (rows: id, printed, reproduced, unit, ratio, settings, assumption, ...),
synthesis.json, report.html and its PNG figures, cache/ (the reusable runs), scenarios/ (every scenario run).
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import metrics
from ..paths import build_dir
from . import cases as C
from . import runs, scenario_io
from . import thesis as TH

AGREE_TOL = 0.25  # a reproduced value "agrees" when within 25 % of the printed one (stated in the report)


def path_from(out_dir: Path, path: Path) -> str:
    """``path`` relative to the output folder, as seeds.json and the report name it (``../build/release``).

    A report is read on other machines and its folder is moved: it names no absolute path of this one.
    """
    return os.path.relpath(Path(path).resolve(), Path(out_dir).resolve())


def probe_raw_estimator(build: Path) -> tuple[str, str]:
    """The [fsw] estimator value that runs the FSW on raw measurements with this build, and a note.

    The flight core's codec accepts 'raw'; the sim's [fsw] validation accepts 'none'. Each is tried with a
    0.1 s run; when neither runs, 'ekf' is used and the note says so (the rows then carry that assumption).
    """
    from .. import runner

    base = scenario_io.load("uys1_pd_ekf")
    tried = []
    for est in ("raw", "none"):
        sc = scenario_io.derive(base, {"simulation.duration_s": 0.1, "fsw.estimator": est})
        with tempfile.TemporaryDirectory() as td:
            p = scenario_io.write(sc, Path(td) / "probe.toml")
            try:
                runner.execute(p, Path(td) / "run", "f64", "inproc", build)
                return est, f"estimator '{est}' runs the FSW on the raw star-tracker measurements"
            except (runner.RunError, OSError) as exc:
                # the message names the probe's temporary folder: keep only the names inside it
                first = str(exc).splitlines()[0].replace(td + os.sep, "").replace(td, ".")
                tried.append(f"'{est}': {first[:160]}")
    return "ekf", ("the raw-measurement mode cannot be run with this build (" + "; ".join(tried) +
                   "): the sim's [fsw] loader accepts estimator = none while the flight core's codec accepts "
                   "only raw; the [001 4.1] tuning runs and the raw arm of [001 4.2] use the EKF instead")


# ---------------------------------------------------------------------------------------------- metrics
MIN_INSIDE_S = 10.0  # a run settles only when it then stays inside for at least this long before its end


def settle_axes(s: runs.Series, bands: tuple[float | None, float | None, float | None]) -> float:
    """Last exit from the per-axis bands (None: axis not used), in seconds; inf when the run has not stayed
    inside for MIN_INSIDE_S at its end (a limit cycle grazing the band is not settled)."""
    idx = [i for i, b in enumerate(bands) if b is not None]
    st = metrics.settling_time(s.t, s.axes_deg[:, idx], [bands[i] for i in idx])
    return st if st <= float(s.t[-1]) - MIN_INSIDE_S else math.inf


def bands(s: runs.Series, window_s: float = 100.0, t0: float | None = None) -> tuple[float, float]:
    """(pitch/yaw, roll) oscillation half-widths: max |error| over the last window_s (or from t0)."""
    start = float(s.t[-1]) - window_s if t0 is None else t0
    b = metrics.band_max(s.t, s.axes_deg, start)
    return float(max(b[0], b[1])), float(b[2])


def q4_settling(s: runs.Series, frac: float = 0.02) -> float:
    dev = 1.0 - s.qe[:, 3]
    return metrics.settling_time(s.t, dev, frac * float(dev[0]))


def angle_settling(s: runs.Series, band_deg: float = 0.5) -> float:
    return metrics.settling_time(s.t, s.angle_deg, band_deg)


# ---------------------------------------------------------------------------------------------- rows
@dataclass
class Row:
    id: str
    printed: Any
    reproduced: Any
    unit: str
    settings: dict[str, Any]
    assumption: str
    kind: str = "value"          # value | upper_bound | lower_bound | claim | approx | info
    explanation: str = ""
    extra: dict[str, Any] | None = None

    def ratio(self) -> float | None:
        if isinstance(self.printed, bool) or isinstance(self.reproduced, bool):
            return None
        if isinstance(self.printed, (int, float)) and isinstance(self.reproduced, (int, float)) and self.printed:
            r = float(self.reproduced) / float(self.printed)
            return r if math.isfinite(r) else None
        return None

    def agrees(self) -> bool | None:
        r = self.reproduced
        if r is None or self.printed is None:
            return None
        if self.kind == "upper_bound":
            return bool(float(r) < float(self.printed))
        if self.kind == "lower_bound":
            return bool(float(r) > float(self.printed))
        if self.kind == "claim":
            return bool(r == self.printed)
        rt = self.ratio()
        return None if rt is None else bool(abs(rt - 1.0) <= AGREE_TOL)

    def to_json(self) -> dict[str, Any]:
        d = {"id": self.id, "printed": _num(self.printed), "reproduced": _num(self.reproduced), "unit": self.unit,
             "ratio": self.ratio(), "settings": self.settings, "assumption": self.assumption, "kind": self.kind,
             "agrees": self.agrees(), "explanation": self.explanation}
        if self.extra:
            d["extra"] = self.extra
        return d


def _num(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, (np.floating,)):
        return _num(float(v))
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def _fin(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _pct(r: Row) -> str:
    rt = r.ratio()
    return "n/a" if rt is None else f"{100 * (rt - 1):+.0f} %"


def _assume(c: C.Case, *more: str) -> str:
    return "; ".join(list(c.assumptions) + list(more))


def pd_rows(cs: dict[str, C.Case], S: dict[str, runs.Series], reduced: bool) -> list[Row]:
    rows: list[Row] = []
    est = next(iter(cs.values())).settings.get("estimator", "raw")
    noise_expl = ("the steady band is set by the star-tracker noise through the loop; the thesis's noise "
                  "distribution and bounds are unstated (1-sigma Gaussian assumed, so band maxima over 100 s "
                  "reach ~3-4 sigma)" +
                  ("; and here the EKF filters the attitude noise the thesis's raw-measurement loop feeds to the "
                   "controller (raw mode unavailable with this build), which narrows the bands, most on roll"
                   if est == "ekf" else ""))

    def settle_expl(r: Row, what: str) -> str:
        if r.reproduced is None:
            return f"does not settle into the {what} within the run: the kd = {r.settings.get('kd')} loop is " \
                   "unstable or limit-cycles against the 2 mNm torque limit here"
        rt = r.ratio() or 0
        if abs(rt - 1) <= AGREE_TOL:
            return f"agrees ({_pct(r)}); the rest is the unstated settling definition and noise realisation"
        return (f"{_pct(r)}: the transient is torque-limited (2 mNm) and the last exit from a narrow band is "
                "sensitive to the noise and to the thesis's unstated sample timing and Euler-angle vs "
                "quaternion error axes")

    # Table 4.1
    kd_list = sorted(int(c.settings["kd"]) for c in cs.values() if c.group == "T4.1")
    for kd in kd_list:
        c = cs[f"T4.1:kd={kd}"]
        s = S[c.name]
        r = Row(f"001:T4.1:kd={kd}:settling_s", TH.T41_SETTLING_S[kd], _fin(settle_axes(s, (1.0, 1.0, 3.0))),
                "s", c.settings, _assume(c))
        r.explanation = settle_expl(r, "+-1/+-3 deg bands")
        rows.append(r)
    if not reduced:
        for grp, table in (("T4.1", TH.T41_BANDS_DEG), ("T4.2", TH.T42_BANDS_DEG)):
            for key, (py, ro) in table.items():
                kds = [1, 2, 3] if key == "kd<4" else [int(key)]
                b = [bands(S[cs[f"{grp}:kd={k}"].name]) for k in kds]
                label = "kd<4" if key == "kd<4" else f"kd={key}"
                c = cs[f"{grp}:kd={kds[0]}"]
                for q, pv, rv in (("band_pitch_yaw_deg", py, max(x[0] for x in b)),
                                  ("band_roll_deg", ro, max(x[1] for x in b))):
                    r = Row(f"001:{grp}:{label}:{q}", pv, rv, "deg", {**c.settings, "kd": kds}, _assume(c))
                    r.explanation = (f"{_pct(r)}: " + noise_expl)
                    rows.append(r)
    if reduced:
        return rows
    # Table 4.2
    for kd in range(1, 11):
        c = cs[f"T4.2:kd={kd}"]
        s = S[c.name]
        st = settle_axes(s, (0.35, 0.35, None))
        if kd in TH.T42_SETTLING_S:
            r = Row(f"001:T4.2:kd={kd}:settling_s", TH.T42_SETTLING_S[kd], _fin(st), "s", c.settings, _assume(c))
            r.explanation = settle_expl(r, "+-0.35 deg band")
            if kd == 6 and r.reproduced is not None and (r.ratio() or 0) < 0.5:
                r.explanation = (f"{_pct(r)}: the thesis's kd = 6 run is at the edge of its instability (kd >= 7) "
                                 "and settles only after 350 s; with a sample every 10 ms the loop is far from "
                                 "unstable (see the kd >= 7 rows), so kd = 6 continues the trend of kd = 1..5 (the "
                                 "2 Hz held-sample rows |st2hz test the sample rate as the cause)")
            rows.append(r)
        else:
            stable = bool(math.isfinite(st) and float(np.max(s.angle_deg[-1000:])) < 1.0)
            r = Row(f"001:T4.2:kd={kd}:stable", False, stable, "bool", c.settings, _assume(c,
                    "stable = settles into the band and the error angle stays < 1 deg over the last 10 s"),
                    kind="claim")
            r.explanation = ("agrees: unstable, as printed" if not stable else
                             "differs: stable here, as a PD with K = k J is for every kd > 0 (per axis "
                             "theta'' = -kp theta - kd theta', and kd dt = 0.07 << 2 at 10 ms); the thesis's "
                             "instability for kd >= 7 must come from something in its implementation it does not "
                             "state (a held 2 Hz sample is tested in the |st2hz rows)")
            rows.append(r)
    # Table 4.3 (+ kd = 2.7 in the text)
    for kd, (ts, py, ro) in list(TH.T43.items()) + [(TH.T43_KD27[0], (TH.T43_KD27[1], TH.T43_KD27[2], None))]:
        c = cs[f"T4.3:kd={kd:g}"]
        s = S[c.name]
        b = bands(s)
        r = Row(f"001:T4.3:kd={kd:g}:settling_s", ts, _fin(settle_axes(s, (0.38, 0.38, None))), "s", c.settings,
                _assume(c))
        r.explanation = settle_expl(r, "+-0.38 deg band")
        rows.append(r)
        for q, pv, rv in (("band_pitch_yaw_deg", py, b[0]), ("band_roll_deg", ro, b[1])):
            if pv is None:
                continue
            r = Row(f"001:T4.3:kd={kd:g}:{q}", pv, rv, "deg", c.settings, _assume(c))
            r.explanation = f"{_pct(r)}: " + noise_expl
            rows.append(r)
    # Table 4.4
    for kd, (ts, py, ro) in TH.T44.items():
        c = cs[f"T4.4:kd={kd:g}"]
        s = S[c.name]
        b = bands(s)
        r = Row(f"001:T4.4:kd={kd:g}:settling_s", ts, _fin(settle_axes(s, (0.38, 0.38, None))), "s", c.settings,
                _assume(c))
        r.explanation = settle_expl(r, "+-0.38 deg band")
        rows.append(r)
        for q, pv, rv in (("band_pitch_yaw_deg", py, b[0]), ("band_roll_deg", ro, b[1])):
            r = Row(f"001:T4.4:kd={kd:g}:{q}", pv, rv, "deg", c.settings, _assume(c))
            r.explanation = f"{_pct(r)}: " + noise_expl
            rows.append(r)
    # Fifth simulation: kp sweep, kd = 2.5 kp
    kps = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    bb = {kp: bands(S[cs[f"S4.1.5:kp={kp:g}"].name]) for kp in kps}
    ref = max(bb[kp][0] for kp in kps if kp <= 1.0)
    grow = next((kp for kp in kps if kp > 1.0 and bb[kp][0] > 1.2 * ref), None)
    c = cs["S4.1.5:kp=1"]
    for kp in kps:
        cc = cs[f"S4.1.5:kp={kp:g}"]
        r = Row(f"001:S4.1.5:kp={kp:g}:band_pitch_yaw_deg", None, bb[kp][0], "deg", cc.settings, _assume(cc),
                kind="info")
        r.explanation = "no number printed (the thesis only states the trend); shown for the kp threshold row"
        rows.append(r)
    r = Row("001:S4.1.5:kp_band_growth_from", TH.S415_KP_GROWTH_FROM, grow, "-", {"kp": kps, "kd": "2.5 kp"},
            _assume(c, "growth = the pitch/yaw band exceeds 1.2 x the largest band for kp <= 1"))
    r.explanation = ("agrees: the band grows from kp = 1.5" if grow == 1.5 else
                     (f"the band first exceeds 1.2x the kp <= 1 value at kp = {grow}" if grow is not None else
                      f"the band does not grow by 20 % up to kp = 3 here ({bb[0.5][0]:.3g} -> {bb[3.0][0]:.3g} deg)")
                     + "; the thesis's threshold depends on its unstated noise model and growth criterion "
                       "(and the raw-measurement loop, see the run section)")
    rows.append(r)
    # Table 4.5
    c = cs["T4.5:kd=2.5"]
    s = S[c.name]
    b = bands(s)
    r = Row("001:T4.5:settling_s", TH.T45[0], _fin(settle_axes(s, (0.38, 0.38, None))), "s", c.settings,
            _assume(c), extra={"settling_0.5deg_angle_s": _fin(angle_settling(s))})
    r.explanation = settle_expl(r, "+-0.38 deg band")
    rows.append(r)
    for q, pv, rv in (("band_pitch_yaw_deg", TH.T45[1], b[0]), ("band_roll_deg", TH.T45[2], b[1])):
        r = Row(f"001:T4.5:{q}", pv, rv, "deg", c.settings, _assume(c))
        r.explanation = f"{_pct(r)}: " + noise_expl
        rows.append(r)
    return rows


def ekf_rows(cs: dict[str, C.Case], S: dict[str, runs.Series]) -> list[Row]:
    rows: list[Row] = []
    ss = {}
    for key in ("ekf", "raw"):
        c = cs[f"S4.2:{key}"]
        s = S[c.name]
        sel = s.t >= 200.0
        ss[key] = (np.sqrt(np.mean(s.axes_deg[sel] ** 2)), np.sqrt(np.mean(np.degrees(s.w[sel]) ** 2)))
        r = Row(f"001:S4.2:{key}:settling_s", TH.S42_SETTLING_UPPER_S, _fin(angle_settling(s)), "s", c.settings,
                _assume(c), kind="upper_bound")
        r.explanation = ("agrees: settles within the printed < 40 s" if r.agrees() else
                         "slower than the printed < 40 s: the thesis's initial condition for Fig 4.1 is not stated")
        rows.append(r)
        b = float(metrics.band_max(s.t, s.angle_deg, 200.0)[0])
        r = Row(f"001:S4.2:{key}:steady_angle_deg", TH.S42_BAND_UPPER_DEG, b, "deg", c.settings, _assume(c),
                kind="upper_bound")
        r.explanation = "agrees: inside +-0.5 deg, as printed" if r.agrees() else "exceeds the 0.5 deg of Fig 4.2"
        rows.append(r)
    c = cs["S4.2:ekf"]
    ra = float(ss["ekf"][0] / ss["raw"][0])
    r = Row("001:S4.2:ekf_over_raw:attitude_rms_ratio", True, bool(ra < 1.0), "bool", c.settings,
            _assume(c, "claim: the EKF attenuates the steady attitude error; ratio of rms over [200, 1000] s"),
            kind="claim", extra={"ratio": ra})
    r.explanation = (f"agrees: the EKF cuts the steady attitude rms to {ra:.2f} of the raw loop's" if ra < 1 else
                     f"differs: ratio {ra:.2f}")
    rows.append(r)
    rw = float(ss["ekf"][1] / ss["raw"][1])
    r = Row("001:S4.2:ekf_over_raw:rate_rms_ratio", True, bool(0.7 < rw < 1.3), "bool", c.settings,
            _assume(c, "claim: the EKF practically does not reduce the rate error (rate is its input); "
                       "'practically not' = ratio within [0.7, 1.3]"), kind="claim", extra={"ratio": rw})
    r.explanation = (f"agrees: rate rms ratio {rw:.2f}, the rate is the filter's input, unfiltered" if r.agrees()
                     else f"differs: rate rms ratio {rw:.2f}")
    rows.append(r)
    return rows


def robust_rows(cs: dict[str, C.Case], S: dict[str, runs.Series]) -> list[Row]:
    rows: list[Row] = []
    laws = ("pd_empirical", "robust_pd", "robust_pid")
    st = {}
    for law in laws:
        c = cs[f"S4.3:nominal:{law}"]
        st[law] = angle_settling(S[c.name])
        r = Row(f"001:S4.3:nominal:{law}:settling_s", None, _fin(st[law]), "s", c.settings,
                _assume(c, "settling: last exit of the true error angle from 0.5 deg"), kind="info")
        r.explanation = "no number printed (Fig 4.6 only); input of the 'PID slowest' claim"
        rows.append(r)
    c = cs["S4.3:nominal:robust_pid"]
    slowest = bool(st["robust_pid"] >= max(st["pd_empirical"], st["robust_pd"]))
    r = Row("001:S4.3:nominal:pid_slowest", True, slowest, "bool", c.settings,
            _assume(c, "claim of [001 4.3]: the PID-type has the longest settling time"), kind="claim")
    r.explanation = "agrees: the integral term slows the PID-type" if slowest else "differs"
    rows.append(r)
    for law in laws:
        c = cs[f"S4.3:perturbed:{law}"]
        s = S[c.name]
        sel = s.t >= C.ROBUST_DURATION_S / 3.0
        mean_p = float(np.mean(s.power[sel]))
        max_p = float(np.max(s.power))
        for q, pv, rv in (("mean_power_W", TH.S43_MEAN_POWER_W[law], mean_p),
                          ("max_power_W", TH.S43_MAX_POWER_W[law], max_p)):
            r = Row(f"001:S4.3:{law}:{q}", pv, rv, "W", c.settings, _assume(c))
            r.explanation = (f"{_pct(r)}: mechanical power |tau w| only, while the thesis interpolates the maker's "
                             "electrical test tables (not given; losses and idle draw not modelled)" +
                             ("; with the printed gains the robust law is bang-bang under the 2 mNm clamp "
                              "(docs/controllers.md), so it commands full torque on practically every step and "
                              "its |tau w| exceeds the PD-empirical's, the reverse of the printed ranking"
                              if law != "pd_empirical" else ""))
            rows.append(r)
        b = float(metrics.band_max(s.t, s.axes_deg[:, 2], 200.0)[0])
        if law == "pd_empirical":
            r = Row(f"001:S4.3:perturbed:{law}:steady_roll_deg", 0.5, b, "deg", c.settings,
                    _assume(c, "claim: the PD-empirical roll error exceeds the 0.5 deg requirement in steady "
                               "state; max |roll| over [200, 300] s"), kind="lower_bound")
        else:
            r = Row(f"001:S4.3:perturbed:{law}:steady_roll_deg", 0.5, b, "deg", c.settings,
                    _assume(c, "claim: the robust laws meet 0.5 deg in steady state; max |roll| over [200, 300] s"),
                    kind="upper_bound")
        r.explanation = ("agrees with the printed behaviour" if r.agrees() else
                         "differs from the printed behaviour: the constant disturbance + 20 % bias leaves a "
                         "different offset with this plant (physical inertia, EKF at 100 Hz)")
        rows.append(r)
    return rows


def ua_rows(cs: dict[str, C.Case], S: dict[str, runs.Series]) -> list[Row]:
    from . import hypotheses as H

    rows: list[Row] = []
    t = {}
    for sim, laws in ((1, ("horri_palmer", "cnbq")), (2, ("horri_palmer", "cnbq")), (3, ("hybrid",))):
        for law in laws:
            c = cs[f"S4.4:sim{sim}:{law}"]
            s = S[c.name]
            t[(sim, law)] = q4_settling(s)
            pv = TH.S44_SETTLING_S["cnbq" if law == "hybrid" else law]
            rid = f"001:S4.4:{law}:settling_s" if sim == 1 else f"001:S4.4:sim{sim}:{law}:settling_s"
            r = Row(rid, pv, _fin(t[(sim, law)]), "s", c.settings, _assume(c), kind="approx",
                    extra={"settling_0.5deg_angle_s": _fin(angle_settling(s)),
                           "final_angle_deg": float(s.angle_deg[-1]),
                           "steady_angle_max_deg": float(np.max(s.angle_deg[s.t >= s.t[-1] - 50.0]))})
            if r.reproduced is None:
                r.explanation = ("does not settle into the 2 % q4 band: the S3S noise through the EKF makes "
                                 "q_i q3/(q1^2+q2^2) near-singular at the reference and w_d' amplifies it "
                                 "(docs/controllers.md); the thesis's noise/EKF settings are unstated")
            elif abs((r.ratio() or 0) - 1) <= AGREE_TOL:
                r.explanation = f"agrees with the printed 'about {pv:g} s' ({_pct(r)}) under the 2 % q4 criterion"
            else:
                r.explanation = f"{_pct(r)} against 'about {pv:g} s': the thesis reads its times off the q4 figure"
            if sim > 1 and r.extra is not None:
                r.explanation += (f"; with the noise the steady error angle stays up to "
                                  f"{r.extra['steady_angle_max_deg']:.2g} deg (near-singular q_i q3/(q1^2+q2^2) "
                                  "and the differenced w_d', docs/controllers.md), larger than Fig 4.17 suggests")
                eps_deg = math.degrees(2.0 * math.acos(1.0 - 1e-4))
                if law == "hybrid" and r.extra["steady_angle_max_deg"] > eps_deg:
                    r.explanation += (f"; the switch |1 - q4| <= 1e-4 ({eps_deg:.2f} deg) is not held in the steady "
                                      "state with that residual, so the hybrid behaves as the CNBQ")
            rows.append(r)
            rows.append(H.q4tol_row(r, s, c))
    for variant in ("noise_only", "all_axes"):
        for law in ("horri_palmer", "cnbq"):
            c = cs[f"S4.4:sim2_{variant}:{law}"]
            s = S[c.name]
            st = q4_settling(s)
            tail = float(np.max(s.angle_deg[s.t >= s.t[-1] - 50.0]))
            r = Row(f"001:S4.4:sim2_{variant}:{law}:settling_s", None, _fin(st), "s", c.settings, _assume(c),
                    kind="info", extra={"steady_angle_max_deg": tail, "final_w_z_deg_s": float(np.degrees(s.w[-1, 2]))})
            r.explanation = (f"diagnostic, not printed: {'noise, no disturbance' if variant == 'noise_only' else 'noise + disturbance on x, y and z'}; "
                             + ("settles" if math.isfinite(st) else "does not settle") +
                             f", error angle over the last 50 s up to {tail:.2g} deg, final z rate "
                             f"{float(np.degrees(s.w[-1, 2])):.2g} deg/s")
            rows.append(r)
    for sim in (1, 2):
        hp, cn = t[(sim, "horri_palmer")], t[(sim, "cnbq")]
        imp = (hp - cn) / hp if math.isfinite(hp) and math.isfinite(cn) else None
        c = cs[f"S4.4:sim{sim}:cnbq"]
        rid = "001:S4.4:improvement" if sim == 1 else f"001:S4.4:sim{sim}:improvement"
        r = Row(rid, TH.S44_IMPROVEMENT, imp, "-", c.settings,
                _assume(c, "improvement = (t_HP - t_CNBQ) / t_HP of the settling times above"), kind="approx")
        r.explanation = ("n/a: a settling time is missing" if imp is None else
                         f"{_pct(r)}: the printed 24 % is (105 - 80)/105 from rounded figure readings")
        rows.append(r)
    return rows


def synthesis_rows(syn: dict[str, Any]) -> list[Row]:
    from ..synthesis import lmi

    rows: list[Row] = []
    for law, printed in (("robust_pd", lmi.PRINTED_PD), ("robust_pid", lmi.PRINTED_PID)):
        ch = syn["chains"][law]
        g = ch["best_gains"] or {}
        names = ["Kp1_diag", "Kp1_off", "kp2", "Kd1_diag", "Kd1_off", "b2"] + (["b1", "ki"] if law == "robust_pid"
                                                                               else ["b1"])
        for n in names:
            pv = getattr(printed, n)
            pv = None if isinstance(pv, float) and math.isnan(pv) else pv
            r = Row(f"001:S4.3:synthesis:{law}:{n}", pv, g.get(n), "-",
                    {"settings": ch["settings"], "best_lambda": ch["best_lambda"]},
                    "LMI objective (thesis silent): smallest gains tr(Kp1) + 3 kp2 + tr(Kd1), margin 1e-3; "
                    "PID k_i: largest within 2x that size; Kp1, Kd1 structured as diagonal/off-diagonal; "
                    "SA seed 1; proposals with a non-positive parameter or an infeasible LMI rejected; "
                    "IAE on the true error quaternion of the nominal [3.27] run (tau_EXT = 0)")
            r.explanation = ("b1 of the PD-type law is not printed" if pv is None else
                             "the LMIs define a set, not a point: the thesis's solver returned a point ~1e3-1e6 "
                             "times larger (a bang-bang law under the 2 mNm clamp); only the gain ratios and b's "
                             "are comparable")
            rows.append(r)
    return rows


# ---------------------------------------------------------------------------------------------- driver
def n_seeds_2hz(reduced: bool) -> int:
    return 2 if reduced else C.ST2HZ_SEEDS


def all_cases(raw_est: str, reduced: bool) -> list[C.Case]:
    out = C.pd_tuning_cases(raw_est, reduced)
    out += C.st2hz_cases(raw_est, reduced, n_seeds_2hz(reduced))
    if not reduced:
        out += C.ekf_cases(raw_est) + C.robust_cases()
    out += C.ua_cases() if not reduced else [c for c in C.ua_cases() if c.name.startswith("S4.4:sim1")]
    return out


def run(out_dir: Path, jobs: int | None = None, reduced: bool = False, build: Path | None = None,
        progress: bool = True, synth: bool = True) -> dict[str, Any]:
    """Run the [001] chapter-4 set; write seeds.json, synthesis.json, report.html; return the seeds dict."""
    t0 = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    b = (build or build_dir()).resolve()
    runner = runs.Runner(out_dir / "cache", b, jobs, progress)  # the CLI decides (a terminal, or forced)
    raw_est, raw_note = probe_raw_estimator(b)
    from . import hypotheses as H
    from . import sampled

    cs = {c.name: c for c in all_cases(raw_est, reduced)}
    for c in cs.values():
        scenario_io.write(c.scenario, out_dir / "scenarios" / f"{scenario_file_stem(c.name)}.toml")
    S = runner.run([runs.job_from(c.name, c.scenario) for c in cs.values()], desc="seeds [001 ch. 4]")
    t_runs = time.perf_counter() - t0
    base = {n: c for n, c in cs.items() if "|" not in n and c.group != "S2HZ"}
    rows = pd_rows(base, S, reduced)
    rows += H.st2hz_rows(cs, S, reduced, n_seeds_2hz(reduced))
    ana = sampled.analysis(1.0, H.T_SAMPLE_S, list(range(0, 11)))
    brows, boundary = H.boundary_rows(cs, S, ana)
    rows += brows
    if not reduced:
        rows += ekf_rows(cs, S) + robust_rows(cs, S)
    rows += ua_rows_reduced(cs, S) if reduced else ua_rows(cs, S)
    syn: dict[str, Any] | None = None
    t_syn = 0.0
    if synth:
        from .. import synthesis

        t1 = time.perf_counter()
        syn = synthesis.run(out_dir, reduced=reduced, cache_dir=out_dir / "cache", build=b,
                            jobs=min(2, runner.jobs or 1))
        t_syn = time.perf_counter() - t1
        rows += synthesis_rows(syn)
    wall = time.perf_counter() - t0
    doc = {
        "seed": "001",
        "source": "UYS-1 thesis [001], chapter 4",
        "reduced": reduced,
        "build": path_from(out_dir, b),
        "raw_estimator": raw_est,
        "raw_estimator_note": raw_note,
        "agree_tolerance": AGREE_TOL,
        "runtime_s": {"total": wall, "runs": t_runs, "synthesis": t_syn},
        "runs": {"ran": runner.ran, "reused": runner.reused, "jobs": runner.jobs, "cases": len(cs)},
        "rows": [r.to_json() for r in rows],
    }
    counts = H.agreement_counts(doc["rows"])
    doc["agreement"] = counts
    doc["sampled_analysis"] = boundary
    doc["hypotheses"] = {"labels": H.labels(n_seeds_2hz(reduced)), "n_seeds_st2hz_noise": n_seeds_2hz(reduced),
                         "verdict": H.verdict(counts, boundary, n_seeds_2hz(reduced))}
    (out_dir / "seeds.json").write_text(json.dumps(doc, indent=1, default=_json_default) + "\n")
    from . import report as R

    R.write(out_dir, doc, cs, S, syn)
    return doc


def ua_rows_reduced(cs: dict[str, C.Case], S: dict[str, runs.Series]) -> list[Row]:
    from . import hypotheses as H

    rows = []
    for law in ("horri_palmer", "cnbq"):
        c = cs[f"S4.4:sim1:{law}"]
        r = Row(f"001:S4.4:{law}:settling_s", TH.S44_SETTLING_S[law], _fin(q4_settling(S[c.name])), "s",
                c.settings, _assume(c), kind="approx")
        r.explanation = "reduced set"
        rows.append(r)
        rows.append(H.q4tol_row(r, S[c.name], c))
    return rows


def scenario_file_stem(name: str) -> str:
    """A case name as a file name: ':' '|' '#' become '_'."""
    return name.replace(":", "_").replace("|", "_").replace("#", "_")


def _json_default(o: Any) -> Any:
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


