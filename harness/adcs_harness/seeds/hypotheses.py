"""Rows of the 2 Hz zero-order-hold star-tracker hypothesis, the |1 - q4| <= 1e-4 criterion, and the count of
printed rows each hypothesis reproduces.

Row ids: the base row's id with a suffix, `|st2hz` (noise-free, one deterministic run), `|st2hz_noise` (the
S3S noise over a seed ensemble: mean, with min, max and every value in `extra`), `|q4tol1e-4` (the
underactuated settling with the hybrid's switching criterion). Rows without a suffix are the base hypothesis
(star tracker every 10 ms; 2 % q4 criterion).
"""

from __future__ import annotations

import math
from typing import Any, Iterable

import numpy as np

from .. import metrics
from . import cases as C
from . import runs, sampled
from . import thesis as TH
from .core import AGREE_TOL, Row, _assume, _fin, _pct, bands, settle_axes

BASE = "base"
HYPOTHESES = (BASE, "st2hz", "st2hz_noise", "q4tol1e-4")


def labels(n_seeds: int = C.ST2HZ_SEEDS) -> dict[str, str]:
    return {BASE: "star tracker every 10 ms (S4.4: 2 % of 1 - q4(0))",
            "st2hz": "star tracker 2 Hz, held, noise-free",
            "st2hz_noise": f"star tracker 2 Hz, held, S3S noise ({n_seeds} seeds)",
            "q4tol1e-4": "S4.4 settling by |1 - q4| <= 1e-4"}


COUNTED_TABLES = ("T4.1", "T4.2", "T4.3", "T4.4", "T4.5", "S4.4")
T_SAMPLE_S = 1.0 / C.ST2HZ_RATE_HZ
Q4_TOL = 1e-4


def hypothesis_of(rid: str) -> str:
    return rid.split("|", 1)[1] if "|" in rid else BASE


def stem_of(rid: str) -> str:
    return rid.split("|", 1)[0]


# ---------------------------------------------------------------------------------------------- counting
def agreement_counts(rows: Iterable[dict[str, Any]], tables: Iterable[str] = COUNTED_TABLES) -> dict[str, Any]:
    """Per hypothesis and table: printed rows and how many agree. A printed row counts when it has a verdict, or
    when nothing was reproduced (e.g. a run that does not settle): that row is a miss.

    `common` counts, per table, only the row stems every hypothesis of that table has, so the hypotheses
    are compared on the same printed numbers."""
    tabs = list(tables)
    per: dict[str, dict[str, dict[str, int]]] = {}
    have: dict[tuple[str, str], dict[str, bool]] = {}
    for r in rows:
        if r.get("printed") is None or (r.get("agrees") is None and r.get("reproduced") is not None):
            continue
        tab = r["id"].split(":")[1]
        if tab not in tabs:
            continue
        h = hypothesis_of(r["id"])
        c = per.setdefault(h, {}).setdefault(tab, {"agree": 0, "rows": 0})
        c["rows"] += 1
        c["agree"] += int(bool(r["agrees"]))
        have.setdefault((tab, stem_of(r["id"])), {})[h] = bool(r["agrees"])
    for h, d in per.items():
        d["total"] = {"agree": sum(v["agree"] for v in d.values()), "rows": sum(v["rows"] for v in d.values())}
    common: dict[str, dict[str, dict[str, int]]] = {}
    for tab in tabs:
        hyps = sorted({h for (t, _), v in have.items() if t == tab for h in v})
        if len(hyps) < 2:
            continue
        stems = [v for (t, _), v in have.items() if t == tab and all(h in v for h in hyps)]
        if not stems:
            continue
        common[tab] = {h: {"agree": sum(v[h] for v in stems), "rows": len(stems)} for h in hyps}
    return {"per_table": per, "common": common}


def verdict(counts: dict[str, Any], boundary: dict[str, Any] | None, n_seeds: int = C.ST2HZ_SEEDS) -> str:
    """One paragraph, every number from the counts and the boundary comparison."""
    lab = labels(n_seeds)
    parts = []
    pd_tabs = [t for t in ("T4.1", "T4.2", "T4.3", "T4.4", "T4.5") if t in counts["common"]]
    tot: dict[str, list[int]] = {}
    for t in pd_tabs:
        for h, v in counts["common"][t].items():
            a = tot.setdefault(h, [0, 0])
            a[0] += v["agree"]
            a[1] += v["rows"]
    if tot:
        top = max(v[0] for v in tot.values())
        best = [h for h in sorted(tot) if tot[h][0] == top]
        parts.append("On the printed PD rows every hypothesis has (" + ", ".join(pd_tabs) + "), rows within "
                     f"tolerance: " + "; ".join(f"{lab[h]} {a}/{n}" for h, (a, n) in sorted(tot.items())) +
                     (f". The evidence favours: {lab[best[0]]}." if len(best) == 1 else
                      ". No hypothesis reproduces more of them (tie: " + ", ".join(lab[h] for h in best) + ")."))
    if boundary:
        parts.append(
            f"Linear stability of the held loop (kp = 1, T = {T_SAMPLE_S:g} s): stable for "
            f"{boundary['kd_lower_bisection']:.4g} < kd < {boundary['kd_upper_bisection']:.6g} (bisection; "
            f"closed form kp T/2 = {boundary['kd_lower_closed_form']:g}, 2/T = {boundary['kd_upper_closed_form']:g}); "
            f"with the plant's free-rotor inertia (J - Js, gain x {boundary.get('plant_gain_pitch', 1.0):.6g}) the "
            f"boundary is kd = {boundary.get('kd_upper_plant', boundary['kd_upper_closed_form']):.6g}; "
            f"simulated (noise-free, 2 mNm limit): the smallest swept kd that does not decay is "
            f"{_g(boundary.get('sim_kd_not_decaying'))} (largest decaying {_g(boundary.get('sim_kd_decaying'))}); "
            f"{_growth_note(boundary)}"
            f"the printed instability starts at kd = {TH.T42_UNSTABLE_FROM_KD}. Above the boundary the 2 mNm "
            "limit turns the divergence into a limit cycle whose amplitude grows with kd" +
            ("." if boundary.get("sim_kd_no_settling_t42") is None else
             "; Table 4.2's own test (settles into +-0.35 deg) first fails at kd = "
             f"{_g(boundary.get('sim_kd_no_settling_t42'))} at 2 Hz."))
    return " ".join(parts)


def _growth_note(boundary: dict[str, Any]) -> str:
    """Measured vs predicted decay per 100 s of the swept runs that stay small-signal (amplitude < 1e-3 deg)."""
    lin = [p for p in boundary.get("sweep", []) if p["pitch_amplitude_last_100s_deg"] < 1e-3
           and p["growth_ratio_last_100s"] is not None and p["growth_ratio_last_100s"] > 1e-6]
    if not lin:
        return ""
    return ("small-signal runs, max |pitch| ratio per 100 s measured vs |z|max^200 of the map with the plant "
            "gain: " + ", ".join(f"kd {p['kd']:g} {p['growth_ratio_last_100s']:.4g} vs {p['growth_ratio_predicted']:.4g}"
                                 for p in lin) + "; ")


def _g(v: Any) -> str:
    return "none" if v is None else f"{v:g}"


# ---------------------------------------------------------------------------------------------- ensembles
def _ens(S: dict[str, runs.Series], name: str, hyp: str, n_seeds: int) -> list[runs.Series]:
    if hyp == "st2hz":
        return [S[f"{name}|st2hz"]] if f"{name}|st2hz" in S else []
    return [S[f"{name}|st2hz_noise#{i}"] for i in range(n_seeds) if f"{name}|st2hz_noise#{i}" in S]


def _agg(vals: list[float]) -> tuple[float | None, dict[str, Any]]:
    """Mean when every run gives a finite value (None otherwise), with min, max, every value and the count."""
    fin = [v for v in vals if math.isfinite(v)]
    ex: dict[str, Any] = {"n_runs": len(vals), "n_finite": len(fin), "values": [_fin(v) for v in vals]}
    if fin:
        ex["min"], ex["max"] = float(min(fin)), float(max(fin))
    mean = float(np.mean(fin)) if fin and len(fin) == len(vals) else None
    if len(vals) > 1:
        ex["mean"] = mean
        if fin:
            ex["median_finite"] = float(np.median(fin))
    return mean, ex


def _lc_deg(s: runs.Series, window_s: float = 100.0) -> float:
    """Steady pitch amplitude: max |pitch| over the last window."""
    return float(np.max(np.abs(s.axes_deg[s.t > float(s.t[-1]) - window_s, 1])))


def _kd_note(kd: float) -> str:
    lo, hi = sampled.jury_bounds(1.0, T_SAMPLE_S)
    rho = sampled.spectral_radius(1.0, kd, T_SAMPLE_S)
    if lo < kd < hi:
        return f"held loop linearly stable at kd = {kd:g} (|z|max = {rho:.3g})"
    return (f"held loop linearly unstable at kd = {kd:g} (|z|max = {rho:.3g} >= 1, boundary kd = 2/T = {hi:g}): the "
            "2 mNm limit holds it in a limit cycle")


def _expl(r: Row, hyp: str, kd: float, what: str, lc: float | None) -> str:
    base = _kd_note(kd) + ("" if lc is None else f" of {lc:.3g} deg pitch (noise-free)")
    if r.reproduced is None:
        unsettled = "" if hyp == "st2hz" or r.extra is None else \
            f" ({r.extra['n_runs'] - r.extra['n_finite']} of {r.extra['n_runs']} seeds)"
        return f"does not settle into the {what}{unsettled}; {base}"
    head = f"agrees ({_pct(r)})" if r.agrees() else _pct(r)
    return f"{head}{_seed_note(r)}; {base}"


def _seed_note(r: Row) -> str:
    """For an ensemble row: the seed range and how many seeds alone are within the tolerance of the printed value."""
    ex = r.extra
    if not ex or ex.get("n_runs", 1) < 2 or "min" not in ex or not isinstance(r.printed, (int, float)):
        return ""
    ok = sum(1 for v in ex["values"] if v is not None and abs(v / float(r.printed) - 1.0) <= AGREE_TOL)
    ex["n_runs_within_tolerance"] = ok
    return (f"; seeds {ex['min']:.4g} .. {ex['max']:.4g}, {ok} of {ex['n_runs']} within "
            f"{100 * AGREE_TOL:.0f} % of the printed value alone")


def st2hz_rows(cs: dict[str, C.Case], S: dict[str, runs.Series], reduced: bool, n_seeds: int) -> list[Row]:
    rows: list[Row] = []
    for hyp in ("st2hz", "st2hz_noise"):
        rows += _pd_hyp_rows(cs, S, hyp, reduced, n_seeds)
    rows += limit_cycle_rows(cs, S)
    return rows


def _pd_hyp_rows(cs: dict[str, C.Case], S: dict[str, runs.Series], hyp: str, reduced: bool,
                 n_seeds: int) -> list[Row]:
    rows: list[Row] = []
    nf = {n: S[f"{n}|st2hz"] for n in cs if f"{n}|st2hz" in S}  # noise-free runs, for the limit cycle

    def case(name: str) -> C.Case:
        return cs[f"{name}|st2hz" if hyp == "st2hz" else f"{name}|st2hz_noise#0"]

    def have(name: str) -> bool:
        return bool(_ens(S, name, hyp, n_seeds))

    def settle(name: str, rid: str, printed: float, bnd: tuple[float | None, float | None, float | None],
               what: str) -> None:
        if not have(name):
            return
        kd = float(cs[name].settings["kd"])
        val, ex = _agg([settle_axes(s, bnd) for s in _ens(S, name, hyp, n_seeds)])
        c = case(name)
        r = Row(f"{rid}|{hyp}", printed, val, "s", c.settings, _assume(c), extra=ex if hyp != "st2hz" else None)
        lc = _lc_deg(nf[name]) if name in nf and not (sampled.jury_bounds(1.0, T_SAMPLE_S)[0] < kd <
                                                      sampled.jury_bounds(1.0, T_SAMPLE_S)[1]) else None
        r.explanation = _expl(r, hyp, kd, what, lc)
        rows.append(r)

    def band_rows(grp: str, label: str, names: list[str], printed: tuple[float, float | None]) -> None:
        if not all(have(n) for n in names):
            return
        per_seed = [[bands(s) for s in _ens(S, n, hyp, n_seeds)] for n in names]
        n_runs = len(per_seed[0])
        for j, (q, pv) in enumerate((("band_pitch_yaw_deg", printed[0]), ("band_roll_deg", printed[1]))):
            if pv is None:
                continue
            val, ex = _agg([max(per_seed[k][i][j] for k in range(len(names))) for i in range(n_runs)])
            c = case(names[0])
            kds = [float(cs[n].settings["kd"]) for n in names]
            r = Row(f"001:{grp}:{label}:{q}|{hyp}", pv, val, "deg", {**c.settings, "kd": kds}, _assume(c),
                    extra=ex if hyp != "st2hz" else None)
            kd = max(kds)
            note = _kd_note(kd)
            src = ("noise-free: the band is the limit cycle alone" if hyp == "st2hz" else
                   "the band is the noise through the held loop plus, above the boundary, the limit cycle")
            r.explanation = f"{'agrees (' + _pct(r) + ')' if r.agrees() else _pct(r)}{_seed_note(r)}; {note}; {src}"
            rows.append(r)

    for kd in sorted(int(c.settings["kd"]) for n, c in cs.items() if c.group == "T4.1" and "|" not in n):
        settle(f"T4.1:kd={kd}", f"001:T4.1:kd={kd}:settling_s", TH.T41_SETTLING_S[kd], (1.0, 1.0, 3.0),
               "+-1/+-3 deg bands")
    for grp, table in (("T4.1", TH.T41_BANDS_DEG), ("T4.2", TH.T42_BANDS_DEG)):
        for key, (py, ro) in table.items():
            kds = [1, 2, 3] if key == "kd<4" else [int(key)]
            band_rows(grp, "kd<4" if key == "kd<4" else f"kd={key}", [f"{grp}:kd={k}" for k in kds], (py, ro))
    if reduced:
        return rows
    for kd in range(1, 11):
        name = f"T4.2:kd={kd}"
        if kd in TH.T42_SETTLING_S:
            settle(name, f"001:T4.2:kd={kd}:settling_s", TH.T42_SETTLING_S[kd], (0.35, 0.35, None),
                   "+-0.35 deg band")
            continue
        ens = _ens(S, name, hyp, n_seeds)
        st = [bool(math.isfinite(settle_axes(s, (0.35, 0.35, None))) and float(np.max(s.angle_deg[-1000:])) < 1.0)
              for s in ens]
        c = case(name)
        r = Row(f"001:T4.2:kd={kd}:stable|{hyp}", False, all(st), "bool", c.settings,
                _assume(c, "stable = settles into the band and the error angle stays < 1 deg over the last 10 s "
                           "(every seed), as for the 10 ms rows"), kind="claim",
                extra={"stable_per_run": st, "limit_cycle_pitch_deg_noise_free": _lc_deg(nf[name])})
        r.explanation = (("agrees: " if r.agrees() else "differs: ") +
                         ("settles into +-0.35 deg" if all(st) else "does not settle into +-0.35 deg") +
                         f"; {_kd_note(kd)} of {_lc_deg(nf[name]):.3g} deg pitch (noise-free)")
        rows.append(r)
    for kd, (ts, py, ro) in list(TH.T43.items()) + [(TH.T43_KD27[0], (TH.T43_KD27[1], TH.T43_KD27[2], None))]:
        settle(f"T4.3:kd={kd:g}", f"001:T4.3:kd={kd:g}:settling_s", ts, (0.38, 0.38, None), "+-0.38 deg band")
        band_rows("T4.3", f"kd={kd:g}", [f"T4.3:kd={kd:g}"], (py, ro))
    for kd, (ts, py, ro) in TH.T44.items():
        settle(f"T4.4:kd={kd:g}", f"001:T4.4:kd={kd:g}:settling_s", ts, (0.38, 0.38, None), "+-0.38 deg band")
        band_rows("T4.4", f"kd={kd:g}", [f"T4.4:kd={kd:g}"], (py, ro))
    settle("T4.5:kd=2.5", "001:T4.5:settling_s", TH.T45[0], (0.38, 0.38, None), "+-0.38 deg band")
    if have("T4.5:kd=2.5"):
        per = [bands(s) for s in _ens(S, "T4.5:kd=2.5", hyp, n_seeds)]
        c = case("T4.5:kd=2.5")
        for j, (q, pv) in enumerate((("band_pitch_yaw_deg", TH.T45[1]), ("band_roll_deg", TH.T45[2]))):
            val, ex = _agg([p[j] for p in per])
            r = Row(f"001:T4.5:{q}|{hyp}", pv, val, "deg", c.settings, _assume(c), extra=ex if hyp != "st2hz" else None)
            r.explanation = (f"{'agrees (' + _pct(r) + ')' if r.agrees() else _pct(r)}; {_kd_note(2.5)}; " +
                             ("noise-free: the stable loop decays, no band" if hyp == "st2hz" else
                              "the band is the noise through the held loop"))
            rows.append(r)
    return rows


def limit_cycle_rows(cs: dict[str, C.Case], S: dict[str, runs.Series]) -> list[Row]:
    """Steady pitch amplitude of the noise-free 2 Hz Table 4.1 runs, with the analytic spectral radius."""
    rows: list[Row] = []
    for n, c in sorted(((n, c) for n, c in cs.items() if c.group == "T4.1" and n.endswith("|st2hz")),
                       key=lambda x: float(x[1].settings["kd"])):
        s = S[n]
        kd = float(c.settings["kd"])
        pitch = s.axes_deg[:, 1]
        dec = sampled.decays(s.t, pitch)
        a_max = accel_limit(c.scenario, 1)
        pred = math.degrees(sampled.limit_cycle_amplitude(1.0, kd, T_SAMPLE_S, a_max))
        pred_roll = math.degrees(sampled.limit_cycle_amplitude(1.0, kd, T_SAMPLE_S, accel_limit(c.scenario, 2)))
        r = Row(f"001:T4.1:kd={kd:g}:limit_cycle_pitch_deg|st2hz", None, _lc_deg(s), "deg", c.settings,
                _assume(c, "amplitude = max |pitch| over the last 100 s of the noise-free run"), kind="info",
                extra={"growth_ratio_last_100s": _fin(sampled.growth_ratio(s.t, pitch)), "decays": dec,
                       "spectral_radius": sampled.spectral_radius(1.0, kd, T_SAMPLE_S),
                       "predicted_bang_bang_orbit_deg": pred, "predicted_roll_orbit_deg": pred_roll})
        r.explanation = ("no number printed; " + _kd_note(kd) +
                         ("; the run decays" if dec else
                          f"; the run does not decay: the torque alternates +-2 mNm every 0.5 s (period-1 s orbit), "
                          f"predicted max |pitch| a_max ((kd T/2 - 1)/kp + T^2/8) = {pred:.4g} deg "
                          f"(roll, if excited: {pred_roll:.3g} deg)"))
        rows.append(r)
    return rows


def boundary_rows(cs: dict[str, C.Case], S: dict[str, runs.Series], ana: dict[str, Any]) -> tuple[list[Row],
                                                                                              dict[str, Any]]:
    """The printed instability from kd = 7 against the analysis and the simulated sweep; returns the rows and
    the boundary summary (sweep table included)."""
    sweep = []
    g = 1.0
    for n, c in sorted(((n, c) for n, c in cs.items() if c.group == "S2HZ"), key=lambda x: float(x[1].settings["kd"])):
        s = S[n]
        pitch = s.axes_deg[:, 1]
        kd = float(c.settings["kd"])
        g = plant_gain(c.scenario, 1)
        sweep.append({"kd": kd, "decays": sampled.decays(s.t, pitch),
                      "growth_ratio_last_100s": _fin(sampled.growth_ratio(s.t, pitch)),
                      "growth_ratio_predicted": sampled.spectral_radius(g, g * kd, T_SAMPLE_S) ** (100.0 / T_SAMPLE_S),
                      "pitch_amplitude_last_100s_deg": _lc_deg(s),
                      "spectral_radius": sampled.spectral_radius(1.0, kd, T_SAMPLE_S)})
    not_dec = [p["kd"] for p in sweep if not p["decays"]]
    dec = [p["kd"] for p in sweep if p["decays"] and (not not_dec or p["kd"] < min(not_dec))]
    no_settle = [float(c.settings["kd"]) for n, c in cs.items()
                 if c.group == "T4.2" and n.endswith("|st2hz") and not math.isfinite(settle_axes(S[n], (0.35, 0.35, None)))]
    summary = {**ana, "sweep": sweep, "plant_gain_pitch": g,
               "kd_upper_plant": ana["kd_upper_closed_form"] / g,
               "sim_kd_not_decaying": min(not_dec) if not_dec else None,
               "sim_kd_decaying": max(dec) if dec else None,
               "sim_kd_no_settling_t42": min(no_settle) if no_settle else None}
    rows: list[Row] = []
    if not sweep:
        return rows, summary
    c = next(c for c in cs.values() if c.group == "S2HZ")
    common = {"kp": 1.0, "T_s": T_SAMPLE_S, "sweep_kd": [p["kd"] for p in sweep]}
    r = Row("001:T4.2:unstable_from_kd|st2hz", float(TH.T42_UNSTABLE_FROM_KD), ana["kd_upper_bisection"], "-",
            common, "linear discrete-time analysis of one axis, theta'' = -kp theta_h - kd omega_h on the sample "
            "held over T = 0.5 s (exact zero-order-hold map, spectral radius = 1 found by bisection); "
            "small-signal, no torque limit")
    r.explanation = (f"{_pct(r)}: the held loop loses stability at kd = 2/T = {ana['kd_upper_closed_form']:g} "
                     f"(pole at z = -1, period 1 s), not at the printed {TH.T42_UNSTABLE_FROM_KD}; "
                     f"it is also unstable below kd = kp T/2 = {ana['kd_lower_closed_form']:g}")
    rows.append(r)
    r = Row("001:T4.2:sim_unstable_from_kd|st2hz", float(TH.T42_UNSTABLE_FROM_KD), summary["sim_kd_not_decaying"],
            "-", common, _assume(c, "smallest swept kd whose noise-free 2 Hz run (0 deg, 2 deg/s pitch) does not "
                                    f"decay: max |pitch| over the last 100 s >= {sampled.NOT_DECAYING_RATIO} x "
                                    "that over the 100 s before"))
    r.explanation = (f"{_pct(r)}: the simulated loop (2 mNm limit, full dynamics) stops decaying between kd = "
                     f"{_g(summary['sim_kd_decaying'])} and {_g(summary['sim_kd_not_decaying'])}, where the "
                     f"analysis puts the boundary ({ana['kd_upper_bisection']:.6g}; "
                     f"{summary['kd_upper_plant']:.6g} with the plant's free-rotor inertia J - Js, "
                     f"{summary['plant_gain_pitch']:.6g} times the PD's gain); the printed kd = "
                     f"{TH.T42_UNSTABLE_FROM_KD} is not the sampled loop's boundary")
    rows.append(r)
    if not any(c.group == "T4.2" and n.endswith("|st2hz") for n, c in cs.items()):
        return rows, summary
    r = Row("001:T4.2:no_settling_from_kd|st2hz", float(TH.T42_UNSTABLE_FROM_KD), summary["sim_kd_no_settling_t42"],
            "-", {"kd": list(range(1, 11))}, _assume(c, "smallest kd of Table 4.2 whose noise-free 2 Hz run does "
                                                     "not settle into +-0.35 deg (pitch, yaw): the table's own test"))
    r.explanation = (("agrees" if r.agrees() else "differs") + f" ({_pct(r)}): above kd = 4 the limit cycle grows "
                     "with kd and first exceeds the +-0.35 deg band at this kd")
    rows.append(r)
    return rows, summary


def accel_limit(scenario: dict[str, Any], axis: int) -> float:
    """Largest body acceleration [rad/s^2] about a principal axis: the wheel torque limit over J - Js."""
    J = float(scenario["spacecraft"]["inertia_kg_m2"][axis])
    ws = [w for w in scenario["actuators"]["wheel"] if abs(float(w["axis_B"][axis])) == 1.0]
    js = sum(float(w["spin_inertia_kg_m2"]) for w in ws)
    return sum(float(w["torque_max_Nm"]) for w in ws) / (J - js)


def plant_gain(scenario: dict[str, Any], axis: int) -> float:
    """J / (J - Js): the PD's torque per unit error on the plant's free-rotor inertia J_w = J - Js a a^T
    (docs/sim.md) relative to the J the PD is built with, for a principal axis carrying one wheel."""
    J = float(scenario["spacecraft"]["inertia_kg_m2"][axis])
    js = sum(float(w["spin_inertia_kg_m2"]) * float(w["axis_B"][axis]) ** 2 for w in scenario["actuators"]["wheel"])
    return J / (J - js)


def q4tol_row(base: Row, s: runs.Series, c: C.Case) -> Row:
    """The underactuated settling by |1 - q4| <= 1e-4 (the hybrid's switching criterion [001 4.4])."""
    st = metrics.settling_time(s.t, 1.0 - s.qe[:, 3], Q4_TOL)
    r = Row(f"{base.id}|q4tol1e-4", base.printed, _fin(st), "s", c.settings,
            _assume(c, "settling: last exit of |1 - q4| from 1e-4 (the criterion the text uses for the hybrid's "
                       "switch; 1e-4 = 1.62 deg error angle)"), kind=base.kind,
            extra={"criterion_2pct_s": base.reproduced})
    if r.reproduced is None:
        tail = float(np.max(1.0 - s.qe[s.t >= s.t[-1] - 50.0, 3]))
        r.explanation = (f"does not settle: 1 - q4 over the last 50 s reaches {tail:.2g} > 1e-4 (the steady "
                         "residual of the noisy runs)")
    else:
        r.explanation = (("agrees" if r.agrees() else "differs") +
                         f" ({_pct(r)}) with the printed 'about {base.printed:g} s' under |1 - q4| <= 1e-4; "
                         f"the 2 % criterion gives {_g(base.reproduced)} s")
    return r

