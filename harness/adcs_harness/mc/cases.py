"""The cases of a campaign: their seeds and dispersed values, their scenario documents, and the check that the
sim ran what a case asked for.

Seeds. Case k of a campaign with seed S has its own numpy SeedSequence([S, k]), spawned into two children: the
first seeds the case's Generator (PCG64), from which the dispersions are sampled in the order of [disperse];
the second gives the sim seed (``simulation.seed``, 63 bits). A case depends on S, k and the campaign's
dispersions only: not on the number of cases, nor on which other cases were made, or in which order.

The FSW's knowledge. Dispersing the plant (inertia, wheels) must not teach the FSW the dispersed values: the
sim derives the FSW's model of the spacecraft from the plant unless ``[fsw.model]`` says otherwise
(docs/sim.md, "The FSW table"). So every case document sets ``[fsw.model]`` to the nominal scenario's
resolved model: its table's J_B (3x3) and one ``[[fsw.model.wheel]]`` per wheel (axis_B, torque_max_Nm,
momentum_max_Nms), which is the model the nominal scenario flies whether it has a ``[fsw.model]`` of its own
or not. The case's table is then the nominal's, except what a dispersed ``fsw.*`` key sets (a dispersed
``fsw.model.*`` key applies on the pinned model: a deliberate knowledge error) and what the FSW period sets
(``simulation.fsw_period_s``: dt_s and the fields converted to steps). check_echo verifies it.

The case document is exactly what ``adcs run SCENARIO --set O1 --set O2 ...`` resolves, O1, O2, ... being its
``[meta] overrides``: ``simulation.seed=...``, ``fsw.model={...}`` (the pinned model), then one
``KEY=VALUE`` per dispersed value in [disperse] order (a wheel failure as the whole resulting
``faults.wheel=[...]`` array), VALUE a TOML literal (floats written to round-trip exactly).
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .. import fswtable
from .. import scenario as scn
from . import dists
from .campaign import Campaign, CampaignError, has_fsw_table, lookup, nominal_view

SIM_SEED_LIMIT = 2**63
ECHO_REL_TOL = 1e-12   # values the loader normalises (unit quaternions, directions): after normalising both
TABLE_REL_TOL = 1e-12  # real table fields (a pinned axis is normalised again by the loader: the last bits move)
MODEL_FIELDS = ("J_B", "n_wheels", "wheel_axis_B", "wheel_torque_max_Nm", "wheel_h_max_Nms", "wheel_enabled")
MODEL_WHEEL_FIELDS = {"axis_B": "wheel_axis_B", "torque_max_Nm": "wheel_torque_max_Nm",
                      "momentum_max_Nms": "wheel_h_max_Nms"}
WHEEL_COLUMN = "faults.wheel.wheel"     # the failed wheel, -1 when the case has no failure
WHEEL_TIME_COLUMN = "faults.wheel.time_s"  # its failure time, nan when none

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


@dataclass(frozen=True)
class Case:
    """One case: its index in the campaign, its sim seed, the value applied at every dispersed key (a
    wheel_failure without a failure in this case has no entry) and its columns (one scalar per component:
    ``initial.w_BN_B_deg_s[1]``, ``spacecraft.inertia_kg_m2[0][1]``; a wheel failure as ``faults.wheel.wheel``
    (int, -1 when none) and ``faults.wheel.time_s`` (float, nan when none); a choice among values of different
    shapes as one string column, the TOML literal of the value)."""

    index: int
    seed: int
    values: dict[str, Any]
    columns: dict[str, Any]


def case_seeds(campaign_seed: int, k: int) -> tuple[np.random.Generator, int]:
    """(the Generator case k samples its dispersions from, its sim seed in [0, 2**63))."""
    if not 0 <= campaign_seed < SIM_SEED_LIMIT or not k >= 0:
        raise ValueError(f"case_seeds: campaign seed {campaign_seed} must be in [0, 2**63), case {k} >= 0")
    values_seq, sim_seq = np.random.SeedSequence([campaign_seed, k]).spawn(2)
    sim_seed = int(sim_seq.generate_state(1, np.uint64)[0]) >> 1
    return np.random.Generator(np.random.PCG64(values_seq)), sim_seed


def toml_literal(v: Any) -> str:
    """v as a one-line TOML literal that tomllib reads back equal (floats by repr: exact round trip)."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        out = []
        for ch in v:
            if ch in '"\\':
                out.append("\\" + ch)
            elif ord(ch) < 0x20 or ord(ch) == 0x7F:
                out.append(f"\\u{ord(ch):04x}")
            else:
                out.append(ch)
        return '"' + "".join(out) + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_literal(e) for e in v) + "]"
    if isinstance(v, Mapping):
        if not v:
            return "{}"
        items = (f"{k if _BARE_KEY.fullmatch(k) else toml_literal(k)} = {toml_literal(e)}" for k, e in v.items())
        return "{ " + ", ".join(items) + " }"
    raise TypeError(f"no TOML literal for {type(v).__name__} {v!r}")


def _table_of(doc: Mapping[str, Any]) -> Mapping[str, Any]:
    """The [table] of an fsw_table.toml document, or the table itself."""
    t = doc.get("table")
    return t if isinstance(t, Mapping) else doc


def fsw_model(nominal_model: Mapping[str, Any]) -> dict[str, Any]:
    """The ``[fsw.model]`` of a resolved table (its [table] or the whole fsw_table.toml document): J_B as a 3x3
    ``inertia_kg_m2`` and one ``wheel`` entry per installed wheel (axis_B, torque_max_Nm, momentum_max_Nms)."""
    t = _table_of(nominal_model)
    missing = [f for f in ("J_B", "n_wheels", "wheel_axis_B", "wheel_torque_max_Nm", "wheel_h_max_Nms") if f not in t]
    if missing:
        raise ValueError(f"the nominal model (fsw_table.toml [table]) lacks {', '.join(missing)}")
    n = int(t["n_wheels"])
    axes = np.asarray(t["wheel_axis_B"], dtype=float).reshape(-1, 3)
    torque = np.asarray(t["wheel_torque_max_Nm"], dtype=float).reshape(-1)
    h = np.asarray(t["wheel_h_max_Nms"], dtype=float).reshape(-1)
    return {
        "inertia_kg_m2": np.asarray(t["J_B"], dtype=float).reshape(3, 3).tolist(),
        "wheel": [{"axis_B": axes[i].tolist(), "torque_max_Nm": float(torque[i]), "momentum_max_Nms": float(h[i])}
                  for i in range(n)],
    }


def _pinned(campaign: Campaign, nominal_model: Mapping[str, Any] | None) -> dict[str, Any] | None:
    if nominal_model is None or not has_fsw_table(campaign.nominal):
        return None
    try:
        return fsw_model(nominal_model)
    except (ValueError, TypeError) as exc:
        raise CampaignError(f"{campaign.path}: {exc}") from None


def _view(campaign: Campaign, model: dict[str, Any] | None) -> dict[str, Any]:
    """The document the dispersions' nominal values are read from."""
    if model is None:
        return nominal_view(campaign.nominal)
    doc = copy.deepcopy(campaign.nominal)
    fsw = doc.setdefault("fsw", {})
    if isinstance(fsw, dict):
        fsw["model"] = copy.deepcopy(model)
    return doc


def _flatten(name: str, v: Any, out: dict[str, Any]) -> None:
    if isinstance(v, list):
        for i, e in enumerate(v):
            _flatten(f"{name}[{i}]", e, out)
    elif isinstance(v, dict):
        for k, e in v.items():
            _flatten(f"{name}.{k}", e, out)
    else:
        out[name] = v


def _fixed_columns(values: list[Any]) -> bool:
    """Whether every choice flattens to the same column names (else the choice is one string column)."""
    names = []
    for v in values:
        cols: dict[str, Any] = {}
        _flatten("", v, cols)
        names.append(list(cols))
    return all(n == names[0] for n in names)


def columns(campaign: Campaign, values: Mapping[str, Any]) -> dict[str, Any]:
    """The columns of a case's values (Case.columns)."""
    out: dict[str, Any] = {}
    for d in campaign.dispersions:
        v = values.get(d.key)
        if d.dist == "wheel_failure":
            out[WHEEL_COLUMN] = int(v["wheels"][0]) if v else -1
            out[WHEEL_TIME_COLUMN] = float(v["time_s"]) if v else math.nan
        elif d.dist == "choice" and not _fixed_columns(d.params["values"]):
            out[d.key] = toml_literal(v)
        else:
            _flatten(d.key, v, out)
    return out


def make_case(campaign: Campaign, k: int, nominal_model: Mapping[str, Any] | None) -> Case:
    """Case k (0 <= k < campaign.cases). nominal_model: the nominal scenario's resolved table (the [table] of
    its fsw_table.toml, ``adcs_sim_node SCENARIO --print-fsw-table``), the nominal of the ``fsw.model.*``
    keys; None for a scenario without an FSW table (open loop)."""
    if not isinstance(k, int) or isinstance(k, bool) or not 0 <= k < campaign.cases:
        raise CampaignError(f"{campaign.path}: case {k!r}: not a case of the campaign (0..{campaign.cases - 1})")
    rng, sim_seed = case_seeds(campaign.seed, k)
    view = _view(campaign, _pinned(campaign, nominal_model))
    values: dict[str, Any] = {}
    for d in campaign.dispersions:
        found, nominal = lookup(view, d.path)
        try:
            v = dists.get(d.dist, d.key).sample(rng, nominal if found else None, d.params)
        except ValueError as exc:
            raise CampaignError(f"{campaign.path}: [disperse] {d.key!r}: case {k}: {exc}") from None
        if v is not None:
            values[d.key] = v
    return Case(index=k, seed=sim_seed, values=values, columns=columns(campaign, values))


def case_document(campaign: Campaign, case: Case, nominal_model: Mapping[str, Any] | None) -> dict[str, Any]:
    """The scenario document of a case: the nominal with simulation.seed = case.seed, [fsw.model] pinned to
    nominal_model (module docstring; not for None or an open-loop scenario), every value of the case applied at
    its key (a wheel failure appended to [[faults.wheel]]), relative paths made absolute against the nominal's
    folder, [meta] source (the nominal's path) and [meta] overrides (what was applied, as --set options)."""
    doc = copy.deepcopy(campaign.nominal)
    overrides: list[str] = []

    def put(key: str, value: Any) -> None:
        text = f"{key}={toml_literal(value)}"
        try:
            scn.apply_override(doc, scn.Override(text=text, key=key, path=scn.parse_key(key), value=value))
        except scn.OverrideError as exc:
            raise CampaignError(f"{campaign.path}: case {case.index}: {exc}") from None
        overrides.append(text)

    put("simulation.seed", case.seed)
    model = _pinned(campaign, nominal_model)
    if model is not None:
        put("fsw.model", model)
    for d in campaign.dispersions:
        if d.key not in case.values:
            continue
        v = case.values[d.key]
        if model is None and d.path[:2] == ("fsw", "model") and not lookup(doc, d.path[:-1])[0]:
            raise CampaignError(f"{campaign.path}: [disperse] {d.key!r}: case {case.index}: the scenario has no "
                                f"[fsw.model] to set it in: give the nominal model (its resolved table) to pin one")
        if d.dist == "wheel_failure":
            found, existing = lookup(doc, d.path)
            v = (copy.deepcopy(existing) if found and isinstance(existing, list) else []) + [v]
        put(d.key, v)
    doc = scn.absolute_paths(doc, campaign.scenario.parent)
    meta = doc.setdefault("meta", {})
    if not isinstance(meta, dict):
        raise CampaignError(f"{campaign.path}: the scenario's 'meta' is {dists.describe(meta)}, not a table")
    meta["source"] = str(campaign.scenario)
    meta["overrides"] = overrides
    return doc


# --- the echo ------------------------------------------------------------------------------------------


def _same(a: Any, b: Any) -> bool:
    """Exact equality of TOML/JSON values (an integer equals the same float; a boolean only a boolean)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool) and a == b
    if dists.is_number(a) and dists.is_number(b):
        return bool(a == b)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


def _close(a: Any, b: Any, rel: float) -> bool:
    """Equality with floats compared to rel relative (per element, of the larger magnitude)."""
    if isinstance(a, bool) or isinstance(b, bool) or not (dists.is_number(a) and dists.is_number(b)):
        if isinstance(a, list) and isinstance(b, list):
            return len(a) == len(b) and all(_close(x, y, rel) for x, y in zip(a, b))
        return _same(a, b)
    if isinstance(a, int) and isinstance(b, int):
        return a == b
    return bool(abs(a - b) <= rel * max(abs(a), abs(b)))


def _direction(v: Any) -> dists.FloatArray | None:
    a = dists.numeric(v)
    if a is None or a.ndim != 1 or not np.linalg.norm(a) > 0:
        return None
    return a / np.linalg.norm(a)


def _differs(path: tuple[scn.Segment, ...], req: Any, echo: Any) -> bool:
    key = scn.format_path(path)
    if dists.QUATERNION_KEYS.fullmatch(key) or dists.UNIT_VECTOR_KEYS.fullmatch(key):
        a, b = _direction(req), _direction(echo)
        return a is None or b is None or a.shape != b.shape or float(np.max(np.abs(a - b))) > ECHO_REL_TOL
    if dists.INERTIA_KEYS.fullmatch(key):
        try:
            return not np.array_equal(dists.inertia_matrix(req), dists.inertia_matrix(echo))
        except ValueError:
            return True
    if isinstance(req, dict) and isinstance(echo, dict):  # the echo may hold the loader's defaults as well
        return any(k not in echo or _differs((*path, k), req[k], echo[k]) for k in req)
    if isinstance(req, list) and isinstance(echo, list) and numeric_free(req):
        return len(req) != len(echo) or any(_differs((*path, i), r, e) for i, (r, e) in enumerate(zip(req, echo)))
    return not _same(req, echo)


def numeric_free(v: list[Any]) -> bool:
    """An array that is not an array of numbers (its elements are compared one by one, by their own keys)."""
    return dists.numeric(v) is None


def _echo_lookup(keys: Mapping[str, Any], path: tuple[scn.Segment, ...]) -> tuple[bool, Any]:
    """The echoed value at path: the entry of the key itself, or inside the entry of the longest key above it."""
    for n in range(len(path), 0, -1):
        k = scn.format_path(path[:n])
        if k in keys:
            return lookup(keys[k], path[n:])
    return False, None


def _check_value(path: tuple[scn.Segment, ...], req: Any, keys: Mapping[str, Any], out: list[str], case: int) -> None:
    key = scn.format_path(path)
    found, echoed = _echo_lookup(keys, path)
    if not found:
        if isinstance(req, dict) and req:
            for k, v in req.items():
                _check_value((*path, k), v, keys, out, case)
        elif isinstance(req, list) and req and numeric_free(req):
            for i, v in enumerate(req):
                _check_value((*path, i), v, keys, out, case)
        else:
            out.append(f"case {case}: {key}: requested {toml_literal(req)}, not in the echo")
        return
    if _differs(path, req, echoed):
        out.append(f"case {case}: {key}: requested {toml_literal(req)}, the sim applied {_shown(echoed)}")


def _shown(v: Any) -> str:
    try:
        return toml_literal(v)
    except TypeError:
        return repr(v)


def _wheel_failure_echoed(req: Mapping[str, Any], echoed: Any) -> bool:
    if not isinstance(echoed, list):
        return False
    return any(isinstance(e, Mapping) and _same(e.get("wheels"), req["wheels"]) and e.get("mode") == req["mode"]
               and _same(e.get("time_s"), req["time_s"]) for e in echoed)


def table_fields_set(keys: list[str], registry: fswtable.Registry | None = None) -> set[str]:
    """The FSW table fields the dispersed keys may change: an ``fsw.NAME`` key its registry field(s) (and
    ``fsw.controller`` ua_law as well: its shorthand names set both), an ``fsw.model.*`` key the model's
    fields, ``simulation.fsw_period_s`` dt_s and the fields converted to steps. registry: read from the build
    only when a key needs it."""
    out: set[str] = set()
    reg = registry

    def get_reg() -> fswtable.Registry:
        nonlocal reg
        if reg is None:
            reg = fswtable.registry()
        return reg

    for key in keys:
        path = scn.parse_key(key)
        if path[0] == "fsw":
            if len(path) == 1:
                out |= {f.name for f in get_reg().fields}
            elif path[1] == "model":
                if len(path) == 2 or (path[2] == "wheel" and len(path) <= 3):
                    out |= set(MODEL_FIELDS)
                elif path[2] == "inertia_kg_m2":
                    out.add("J_B")
                elif path[2] == "wheel" and len(path) == 4:
                    out |= set(MODEL_WHEEL_FIELDS.values())
                elif path[2] == "wheel" and isinstance(path[4], str) and path[4] in MODEL_WHEEL_FIELDS:
                    out.add(MODEL_WHEEL_FIELDS[path[4]])
            else:
                name = str(path[1])
                target = {"ki": "robust_pid_ki"}.get(name)
                out |= {f.name for f in get_reg().fields if f.key == name or f.name == target}
                if name == "controller":
                    out.add("ua_law")
        elif path[:2] == ("simulation", "fsw_period_s"):
            out.add("dt_s")
            out |= steps_fields(get_reg())
    return out


def steps_fields(reg: fswtable.Registry) -> set[str]:
    """The fields whose [fsw] key, in seconds, is converted to FSW steps (integer fields set by a ``*_s`` key:
    fdir_persist_steps from fdir_persist_s)."""
    return {f.name for f in reg.fields if f.kind == "int" and f.key.endswith("_s")}


def check_echo(case: Case, echo: Mapping[str, Any], case_table: Mapping[str, Any], nominal_table: Mapping[str, Any],
               *, registry: fswtable.Registry | None = None) -> list[str]:
    """What the sim ran against what the case asked for: one line per mismatch, [] when they agree.

    echo: the sim's ``--echo`` document, ``{"keys": {dotted key: value as applied}, "fsw_table": {...}}``.
    case_table, nominal_table: the [table] (or the whole document) of the case's and the nominal's
    fsw_table.toml. Checked:

    * every value of the case against its key in ``echo["keys"]`` (the key's own entry, or an element of the
      entry of a key above it): exactly, except unit quaternions and directions (the loader normalises them:
      both normalised, then within 1e-12) and inertias (3 numbers are the diagonal of the echoed 3x3); a wheel
      failure must be one of the echoed ``faults.wheel`` entries (wheels, mode and time_s equal);
    * every field of the case's table equal to the nominal's (real numbers within 1e-12 relative: a pinned
      axis is normalised again), except the fields a dispersed key sets (table_fields_set).
    """
    out: list[str] = []
    keys = echo.get("keys") if isinstance(echo, Mapping) else None
    if not isinstance(keys, Mapping):
        out.append(f"case {case.index}: the echo has no \"keys\" table")
        keys = {}
    for key, req in case.values.items():
        path = scn.parse_key(key)
        if key == dists.WHEEL_FAILURE_KEY:
            found, echoed = _echo_lookup(keys, path)
            if not _wheel_failure_echoed(req, echoed):
                out.append(f"case {case.index}: {key}: the requested failure {toml_literal(req)} is not in the "
                           f"echoed list {_shown(echoed) if found else '(not in the echo)'}")
        else:
            _check_value(path, req, keys, out, case.index)
    ct, nt = _table_of(case_table), _table_of(nominal_table)
    expected = table_fields_set(list(case.values), registry)
    for name in dict.fromkeys([*nt, *ct]):
        if name in expected:
            continue
        if name not in ct:
            out.append(f"case {case.index}: fsw table {name}: missing from the case's table")
        elif name not in nt:
            out.append(f"case {case.index}: fsw table {name}: not in the nominal table")
        elif not _close(ct[name], nt[name], TABLE_REL_TOL):
            out.append(f"case {case.index}: fsw table {name}: {_shown(ct[name])}, the nominal's is {_shown(nt[name])}"
                       " (no dispersed key sets it: the FSW did not keep its nominal knowledge)")
    return out
