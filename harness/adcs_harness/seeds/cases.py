"""The simulations of [001] chapter 4 as scenarios derived from the committed templates of scenarios/.

Every case records the settings it uses and the assumptions made where the thesis is silent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from . import scenario_io

# [001 3.27] initial condition normalised (45 deg about x, then y, then z: the "45 deg on every angle" of the
# fourth simulation of [001 4.1]); the committed robust scenarios use the same numbers.
Q_327 = [0.4619335, 0.1913139, 0.4619335, 0.7325531]
Q_PITCH_90 = [0.0, math.sin(math.pi / 4), 0.0, math.cos(math.pi / 4)]
Q_PITCH_180 = [0.0, 1.0, 0.0, 0.0]
Q_IDENTITY = [0.0, 0.0, 0.0, 1.0]

PD_DURATION_S = 500.0   # Table 4.2 prints a settling time of 349.76 s: the runs are longer than that
S42_DURATION_S = 1000.0  # Figs 4.2 and 4.4 show t in [200, 1000] s
ROBUST_DURATION_S = 300.0  # T_MAX of Table 4.6
UA1_DURATION_S = 200.0
UA2_DURATION_S = 600.0  # the orbital disturbance has a 6000 s period; settling needs ~ 120 s

# Common assumptions (thesis silent), quoted in every row that depends on them.
A_ST = ("star tracker sampled every 10 ms, one sample per FSW step (the thesis's Matlab loop runs at "
        "dt = 0.01 s [001 4.4] and its figures need frequent samples; the S3S datasheet says 2 Hz)")
A_NOISE = ("S3S accuracies 0.002/0.002/0.02 deg and 0.03/0.03/0.3 deg/s [001 Table 3.1] used as 1-sigma of "
           "white Gaussian noise, independent per axis and sample (not as uniform limits)")
A_AXES = ("per-axis error 2 q_e,i q_e,4 of the true error quaternion [001 3.10] (x yaw, y pitch, z roll), "
          "reference = identity")
A_BAND = "oscillation band = max |error| per axis over the last 100 s of the run"


@dataclass
class Case:
    """One simulation: a scenario and what it is for."""

    name: str                 # unique job name
    group: str                # table or section id, e.g. "T4.1"
    scenario: dict[str, Any]
    settings: dict[str, Any]
    assumptions: list[str] = field(default_factory=list)


def _pd_raw(estimator: str, duration_s: float, q0: list[float], w0_deg_s: list[float], kp: float, kd: float,
            name: str) -> dict[str, Any]:
    base = scenario_io.load("uys1_pd_ekf")
    return scenario_io.derive(base, {
        "meta.name": name, "meta.description": f"seeds {name}",
        "simulation.duration_s": duration_s,
        "initial.q_BN": q0, "initial.w_BN_B_deg_s": w0_deg_s,
        "fsw": {"estimator": estimator, "controller": "pd", "kp": float(kp), "kd": float(kd)},
    })


def pd_tuning_cases(raw_estimator: str, reduced: bool = False) -> list[Case]:
    """The six PD-empirical tuning simulations of [001 4.1] (raw star-tracker measurements)."""
    est_note = ("estimator raw (measurements used directly, [001 4.1])" if raw_estimator == "raw" else
                f"estimator {raw_estimator}: the raw-measurement mode could not be run with this build "
                "(see the report); the thesis uses the raw measurements here")
    common = [A_ST, A_NOISE, A_AXES, A_BAND, est_note]
    out: list[Case] = []
    d = PD_DURATION_S

    def add(group: str, key: str, q0: list[float], w0: list[float], kp: float, kd: float, ic: str,
            extra: list[str]) -> None:
        name = f"{group}:{key}"
        out.append(Case(name, group, _pd_raw(raw_estimator, d, q0, w0, kp, kd, name.replace(":", "_")),
                        {"kp": kp, "kd": kd, "initial": ic, "duration_s": d, "estimator": raw_estimator},
                        common + extra))

    kds41 = [1, 5, 10] if reduced else list(range(1, 11))
    for kd in kds41:
        add("T4.1", f"kd={kd}", Q_PITCH_90, [0.0, 0.0, 0.0], 1.0, kd, "90 deg pitch, no rate",
            ["settling: last exit from +-1 deg (pitch, yaw) and +-3 deg (roll), as printed"])
    if reduced:
        return out
    for kd in range(1, 11):
        add("T4.2", f"kd={kd}", Q_IDENTITY, [0.0, 2.0, 0.0], 1.0, kd, "0 deg, 2 deg/s pitch",
            ["settling: last exit from +-0.35 deg on pitch and yaw (roll excluded: its printed noise band "
             "+-0.4 deg at kd = 4 exceeds 0.35 deg, yet a settling time is printed)"])
    for kd in (2.0, 2.7, 3.0, 4.0, 5.0, 6.0):
        add("T4.3", f"kd={kd:g}", Q_PITCH_90, [0.0, 2.0, 0.0], 1.0, kd, "90 deg pitch + 2 deg/s pitch",
            ["settling: last exit from +-0.38 deg on pitch and yaw (roll excluded: printed roll bands up to "
             "+-1.0 deg exceed 0.38 deg)"])
    for kd in (2.5, 3.0, 3.5, 4.0):
        add("T4.4", f"kd={kd:g}", Q_327, [2.0, 2.0, 2.0], 1.0, kd,
            "45 deg on every angle (= q(0) of [001 3.27]) + 2 deg/s on every axis",
            ["settling band not printed: +-0.38 deg on pitch and yaw as in the third simulation it extends"])
    for kp in (0.5, 1.0, 1.5, 2.0, 2.5, 3.0):
        add("S4.1.5", f"kp={kp:g}", Q_327, [2.0, 2.0, 2.0], kp, 2.5 * kp,
            "initial condition not printed: the fourth simulation's (45 deg, 2 deg/s on every axis)",
            ["kd = 2.5 kp [001 4.1, fifth simulation]"])
    add("T4.5", "kd=2.5", Q_PITCH_180, [0.0, 2.0, 0.0], 1.0, 2.5, "180 deg pitch + 2 deg/s pitch",
        ["settling band not printed: +-0.38 deg on pitch and yaw as in the third and fourth simulations"])
    return out


def ekf_cases(raw_estimator: str) -> list[Case]:
    """[001 4.2]: the PD-empirical with the EKF and with the raw star-tracker measurements."""
    out = []
    for key, est in (("ekf", "ekf"), ("raw", raw_estimator)):
        name = f"S4.2:{key}"
        sc = _pd_raw(est, S42_DURATION_S, Q_327, [2.0, 2.0, 2.0], 1.0, 2.5, name.replace(":", "_"))
        out.append(Case(name, "S4.2", sc, {"kp": 1.0, "kd": 2.5, "estimator": est, "duration_s": S42_DURATION_S,
                                           "initial": "45 deg every angle + 2 deg/s every axis"},
                        [A_ST, A_NOISE, A_AXES,
                         "initial condition not printed: the fourth simulation's (Fig 4.1 settles in < 40 s, "
                         "as Table 4.4 does at kd = 2.5)",
                         "EKF Q, R of [001 4.1, 4.2] in the constraint-respecting form (docs/ekf.md)",
                         "settling: last exit of the true error angle from 0.5 deg; steady band over [200, 1000] s"]
                        + ([] if key == "ekf" or est != "ekf" else
                           ["the raw arm runs the EKF too (raw mode unavailable with this build): the comparison "
                            "is void until the sim accepts a raw estimator"])))
    return out


def robust_cases() -> list[Case]:
    """[001 4.3]: PD-empirical, robust PD-type and PID-type with the printed gains, nominal and perturbed."""
    out = []
    laws = {"pd_empirical": ("pd", {"kp": 1.0, "kd": 2.5}), "robust_pd": ("robust_pd", {}),
            "robust_pid": ("robust_pid", {})}
    for case, base_name in (("nominal", "uys1_robust_pd"), ("perturbed", "uys1_perturbed")):
        base = scenario_io.load(base_name)
        for key, (ctrl, extra) in laws.items():
            name = f"S4.3:{case}:{key}"
            sc = scenario_io.derive(base, {
                "meta.name": name.replace(":", "_"), "simulation.duration_s": ROBUST_DURATION_S,
                "initial.q_BN": Q_327, "initial.w_BN_B_deg_s": [2.0, 2.0, 2.0],
                "fsw": {"estimator": "ekf", "controller": ctrl, **extra},
            })
            ass = [A_ST, A_NOISE, A_AXES,
                   "initial condition not printed for [001 4.3]: q(0), w(0) of the tuning problem (3.27)",
                   "gains: the flight core's defaults = the printed [001 4.3, 4.4] gains (docs/controllers.md)"]
            if case == "perturbed":
                ass += ["perturbations of [001 4.3]: 1e-5 N m sinusoid (10 s) + 1e-5 N m constant on every body "
                        "axis, 4e-4 N m bias on the three wheels, physical parallel-axis inertia (the printed "
                        "[001 4.5] has J12 and J23 swapped, docs/sim.md), star tracker blind while pitch and yaw "
                        "are both in [0.5, 3] deg",
                        "power: mechanical sum |tau_i w_i| of the three wheels (no motor losses, no idle "
                        "electronics); the thesis interpolates the maker's test tables, not given. Mean over "
                        "the steady state [100, 300] s (T_MIN..T_MAX of Table 4.6), max over the whole run"]
            out.append(Case(name, "S4.3", sc, {"law": key, "case": case, "duration_s": ROBUST_DURATION_S}, ass))
    return out


def ua_cases() -> list[Case]:
    """[001 4.4]: first (noise-free), second (noisy, EKF, orbital disturbance) and third (hybrid) simulations."""
    out = []
    tmpl = {"horri_palmer": "uys1_ua_horri_palmer", "cnbq": "uys1_ua_proposed", "hybrid": "uys1_ua_hybrid"}
    settle = ("settling: last exit of |1 - q4| from 2 % of its initial deviation (1 - 0.9220), i.e. the 2 % "
              "criterion on the q4 curves of Figs 4.15 and 4.18 the thesis reads its times from")
    for law in ("horri_palmer", "cnbq"):
        base = scenario_io.load(tmpl[law])
        name = f"S4.4:sim1:{law}"
        sc = scenario_io.derive(base, {"meta.name": name.replace(":", "_"), "simulation.duration_s": UA1_DURATION_S})
        out.append(Case(name, "S4.4", sc, {"law": law, "simulation": 1, "noise": False,
                                           "duration_s": UA1_DURATION_S},
                        [settle, "noise-free star tracker at 100 Hz into the EKF (the first simulation has no "
                         "noise and no estimator; the EKF then follows the measurement)", A_ST]))
    for sim, laws in ((2, ("horri_palmer", "cnbq")), (3, ("hybrid",))):
        for law in laws:
            base = scenario_io.load(tmpl[law])
            noisy = scenario_io.load("uys1_pd_ekf")["sensors"]["star_tracker"]
            name = f"S4.4:sim{sim}:{law}"
            sc = scenario_io.derive(base, {
                "meta.name": name.replace(":", "_"), "simulation.duration_s": UA2_DURATION_S,
                "sensors.star_tracker": noisy,
                "environment.profile": [{"kind": "sinusoid", "torque_Nm": [5e-7, 5e-7, 0.0], "period_s": 6000.0}],
            })
            out.append(Case(name, "S4.4", sc, {"law": law, "simulation": sim, "noise": True,
                                               "duration_s": UA2_DURATION_S},
                            [settle, A_ST, A_NOISE, "orbital disturbance 5e-7 N m sinusoid, 6000 s period, on the actuated "
                             "x and y axes: the thesis does not say which axes; on z nothing can remove the momentum "
                             "it builds (the z rate grows, diagnostic rows all_axes), which contradicts the "
                             "printed ~80 s settling and bounded steady oscillation",
                             f"duration {UA2_DURATION_S:g} s (not a full 6000 s orbit)"]))
    # Diagnostics (not in the thesis): the second simulation with the noise only, and with the disturbance on
    # every axis (z included).
    for variant in ("noise_only", "all_axes"):
        for law in ("horri_palmer", "cnbq"):
            base = scenario_io.load(tmpl[law])
            name = f"S4.4:sim2_{variant}:{law}"
            ch: dict[str, Any] = {"meta.name": name.replace(":", "_"), "simulation.duration_s": UA2_DURATION_S}
            ch["sensors.star_tracker"] = scenario_io.load("uys1_pd_ekf")["sensors"]["star_tracker"]
            if variant == "all_axes":
                ch["environment.profile"] = [{"kind": "sinusoid", "torque_Nm": [5e-7, 5e-7, 5e-7],
                                              "period_s": 6000.0}]
            out.append(Case(name, "S4.4", scenario_io.derive(base, ch),
                            {"law": law, "simulation": f"2, {variant.replace('_', ' ')} (diagnostic)",
                             "duration_s": UA2_DURATION_S},
                            [settle, A_ST, A_NOISE] + ([] if variant == "noise_only" else
                             ["orbital disturbance 5e-7 N m, 6000 s, on every body axis including the unactuated z"])))
    return out


# ---------------------------------------------------------------------------------------------- 2 Hz hypothesis
# Second hypothesis for the raw-measurement PD runs of [001 4.1]: the star tracker at its S3S datasheet rate,
# the sample held between samples, the PD at 100 Hz on the held value.
ST2HZ_RATE_HZ = 2.0
ST2HZ_SEEDS = 5  # noise ensemble per case: the committed seed and the next four (keeps the full run ~10 min)
ST2HZ_GROUPS = ("T4.1", "T4.2", "T4.3", "T4.4", "T4.5")
# Fine sweep around the analytic boundary kd = 2/T = 4 (noise-free, Table 4.2 initial condition).
ST2HZ_SWEEP_KD = (3.8, 3.9, 3.95, 3.98, 3.99, 4.0, 4.01, 4.02, 4.05, 4.1, 4.2, 4.5)
A_ST2HZ = ("star tracker at 2 Hz (S3S datasheet): a sample every 0.5 s, held unchanged by the raw estimator "
           "until the next one (zero-order hold of q and w: no latency, so no propagation), PD at 100 Hz on the "
           "held value, so the torque command is constant over each 0.5 s")
A_NOISE_FREE = "noise-free star tracker (deterministic run)"


def _st2hz(c: Case, name: str, noise: bool, seed: int | None) -> Case:
    ch: dict[str, Any] = {"meta.name": name.replace(":", "_").replace("|", "_").replace("#", "_"),
                          "sensors.star_tracker.rate_hz": ST2HZ_RATE_HZ,
                          "sensors.star_tracker.noise_enabled": noise}
    if seed is not None:
        ch["simulation.seed"] = seed
    settings = {**c.settings, "star_tracker_rate_hz": ST2HZ_RATE_HZ, "noise": noise}
    if seed is not None:
        settings["seed"] = seed
    ass = [a for a in c.assumptions if a not in (A_ST, A_NOISE)] + [A_ST2HZ, A_NOISE if noise else A_NOISE_FREE]
    return Case(name, c.group, scenario_io.derive(c.scenario, ch), settings, ass)


def st2hz_cases(raw_estimator: str, reduced: bool = False, n_seeds: int = ST2HZ_SEEDS) -> list[Case]:
    """The raw-measurement PD runs again at 2 Hz: `<name>|st2hz` noise-free, `<name>|st2hz_noise#i` with the
    noise and seed (committed seed + i), and the noise-free fine sweep `S2HZ:sweep:kd=K` around kd = 4."""
    base = [c for c in pd_tuning_cases(raw_estimator, reduced) if c.group in ST2HZ_GROUPS]
    seed0 = int(scenario_io.load("uys1_pd_ekf")["simulation"]["seed"])
    out: list[Case] = []
    for c in base:
        out.append(_st2hz(c, f"{c.name}|st2hz", False, None))
        if reduced and c.settings["kd"] != 5:
            continue
        for i in range(n_seeds):
            out.append(_st2hz(c, f"{c.name}|st2hz_noise#{i}", True, seed0 + i))
    sweep = (3.9, 4.1) if reduced else ST2HZ_SWEEP_KD
    for kd in sweep:
        name = f"S2HZ:sweep:kd={kd:g}"
        c = Case(name, "S2HZ", _pd_raw(raw_estimator, PD_DURATION_S, Q_IDENTITY, [0.0, 2.0, 0.0], 1.0, kd,
                                       name.replace(":", "_")),
                 {"kp": 1.0, "kd": kd, "initial": "0 deg, 2 deg/s pitch", "duration_s": PD_DURATION_S,
                  "estimator": raw_estimator}, [A_AXES])
        out.append(_st2hz(c, name, False, None))
    return out
