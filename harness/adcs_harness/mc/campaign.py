"""Monte Carlo campaign files: load and validate them before anything runs.

A campaign names a nominal scenario, how many cases to make and the seed they are made from, and the values
to disperse::

    [campaign]
    scenario = "uys1_pd_mekf_2hz.toml"   # relative to the campaign file, or absolute
    cases = 500                           # 1 .. 1,000,000
    seed = 2026                           # 0 .. 2**63 - 1
    [disperse]
    "initial.q_BN" = { dist = "uniform_rotation" }
    "initial.w_BN_B_deg_s" = { dist = "uniform_ball", radius = 1.0 }
    "spacecraft.inertia_kg_m2" = { dist = "normal", rel_sigma = 0.05 }
    "actuators.wheel[1].torque_max_Nm" = { dist = "uniform", low = 1.6e-3, high = 2.0e-3 }
    "sensors.star_tracker.rate_hz" = { dist = "choice", values = [1.0, 2.0, 4.0] }
    "faults.wheel" = { dist = "wheel_failure", mode = "stuck", time_s = { low = 50.0, high = 250.0 } }

A key of ``[disperse]`` is a key of the ``--set`` key space (adcs_harness.scenario: a dotted TOML path into the
scenario, array indices from 0), quoted; a dotted bare key (``initial.q_BN = {...}``) means the same. Its
inline table is ``dist`` and the distribution's parameters (adcs_harness.mc.dists). The dispersions are
sampled in the order of ``[disperse]``. ``[disperse]`` may be empty or absent: the cases then differ by
their simulation seed only.

A key must exist in the nominal scenario, except:

* ``faults.wheel`` for wheel_failure (the failure is appended to the case's ``[[faults.wheel]]``);
* ``fsw.NAME`` where NAME is a key of the FSW table registry (``adcs_table_tool --json``, field ``key``):
  the FSW's default then applies in the nominal, so only distributions that do not need a nominal value
  (uniform, choice, normal with ``mean``, uniform_ball with ``center``, uniform_rotation) can be used, and
  their values must be of the field's type;
* the FSW's model of the spacecraft, ``fsw.model.inertia_kg_m2`` and ``fsw.model.wheel[i].axis_B``,
  ``.torque_max_Nm``, ``.momentum_max_Nms``, which every case pins to the nominal scenario's resolved model
  (mc/cases.py) and which default, as in the sim's loader, to ``spacecraft.inertia_kg_m2`` and
  ``[[actuators.wheel]]``.

Refused as well: ``simulation.seed`` (every case has its own, from the campaign seed) and ``meta.*``; a key
dispersed twice or inside another dispersed key; a single element of a value the loader checks or
normalises as a whole (a unit quaternion, a wheel axis or other direction, an inertia); on a quaternion key
anything but uniform_rotation, misalignment and choice, on an inertia key anything but normal and choice.

Every problem is a CampaignError whose one-line message names the campaign file, the table or key and what is
wrong.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from .. import fswtable
from .. import scenario as scn
from . import dists

CAMPAIGN_KEYS = ("scenario", "cases", "seed")
TOP_TABLES = ("campaign", "disperse")
MAX_CASES = 1_000_000
SEED_LIMIT = 2**63
# Keys of the FSW's model of the spacecraft that a case pins (fsw.model), and the table fields they set.
MODEL_WHEEL_KEYS = ("axis_B", "torque_max_Nm", "momentum_max_Nms")
QUATERNION_DISTS = ("uniform_rotation", "misalignment", "choice")
INERTIA_DISTS = ("normal", "choice")
FSW_KEY_ALIASES = {"ki": "robust_pid_ki"}  # kept [fsw] shorthands (docs/sim.md): key -> the field it sets


class CampaignError(ValueError):
    """A campaign that cannot be run; the one-line message names the file, the table or key, and the fault."""


@dataclass(frozen=True)
class Dispersion:
    """One entry of [disperse]: the key, the distribution's name and its parameters (as written, with the
    defaults that depend on the scenario filled in: wheel_failure's ``wheels``)."""

    key: str
    dist: str
    params: dict[str, Any]

    @property
    def path(self) -> tuple[scn.Segment, ...]:
        return scn.parse_key(self.key)


@dataclass(frozen=True)
class Campaign:
    """A validated campaign: its file, the nominal scenario (absolute path and parsed document), the number of
    cases, the seed and the dispersions in file order."""

    path: Path
    scenario: Path
    cases: int
    seed: int
    dispersions: tuple[Dispersion, ...]
    nominal: dict[str, Any]


def lookup(doc: Any, path: tuple[scn.Segment, ...]) -> tuple[bool, Any]:
    """(True, value) at path in doc, (False, None) when a table key is missing or an index past the end."""
    cur = doc
    for seg in path:
        if isinstance(seg, int):
            if not isinstance(cur, list) or seg >= len(cur):
                return False, None
        elif not isinstance(cur, dict) or seg not in cur:
            return False, None
        cur = cur[seg]
    return True, cur


def has_fsw_table(doc: Mapping[str, Any]) -> bool:
    """Whether the sim resolves an FSW table for the scenario (every scenario but an open-loop one: [openloop]
    without [fsw])."""
    return not ("openloop" in doc and "fsw" not in doc)


def nominal_view(doc: Mapping[str, Any]) -> dict[str, Any]:
    """The nominal scenario with the FSW's model of the spacecraft written out as the sim's loader derives it
    (``fsw.model.inertia_kg_m2`` from ``spacecraft.inertia_kg_m2``, ``[[fsw.model.wheel]]`` from
    ``[[actuators.wheel]]``, a wheel entry's missing limits from the same-index actuator), so that the keys
    ``fsw.model.*`` a case pins have a nominal value."""
    out = copy.deepcopy(dict(doc))
    if not has_fsw_table(out) or not isinstance(out.get("fsw", {}), dict):
        return out
    fsw = out.setdefault("fsw", {})
    model = fsw.get("model", {})
    if not isinstance(model, dict):
        return out
    sc = out.get("spacecraft")
    if "inertia_kg_m2" not in model and isinstance(sc, dict) and "inertia_kg_m2" in sc:
        model["inertia_kg_m2"] = copy.deepcopy(sc["inertia_kg_m2"])
    acts = out.get("actuators", {}).get("wheel") if isinstance(out.get("actuators"), dict) else None
    acts = acts if isinstance(acts, list) else []
    if "wheel" not in model:
        model["wheel"] = [{k: copy.deepcopy(w[k]) for k in MODEL_WHEEL_KEYS if k in w} for w in acts
                          if isinstance(w, dict)]
    elif isinstance(model["wheel"], list):
        for i, w in enumerate(model["wheel"]):
            if isinstance(w, dict) and i < len(acts) and isinstance(acts[i], dict):
                for k in MODEL_WHEEL_KEYS[1:]:
                    if k not in w and k in acts[i]:
                        w[k] = copy.deepcopy(acts[i][k])
    fsw["model"] = model
    return out


def _whole_value_parent(path: tuple[scn.Segment, ...]) -> str | None:
    """The key of a value checked as a whole (quaternion, direction, inertia) that path is an element of."""
    for n in range(1, len(path)):
        k = scn.format_path(path[:n])
        if dists.QUATERNION_KEYS.fullmatch(k) or dists.UNIT_VECTOR_KEYS.fullmatch(k) or dists.INERTIA_KEYS.fullmatch(k):
            return k
    return None


def _fsw_field(reg: fswtable.Registry, name: str) -> fswtable.Field | None:
    target = FSW_KEY_ALIASES.get(name)
    for f in reg.fields:
        if (target is not None and f.name == target) or (target is None and f.key == name):
            return f
    return None


def _field_value_error(f: fswtable.Field, v: Any, reg: fswtable.Registry, name: str) -> str | None:
    """Why v cannot be the value of the [fsw] key of field f (None when it can)."""
    if f.kind == "enum":
        names = {a for aliases in f.enums for a in aliases}
        if name == "controller":  # controller = "<ua_law name>" is the underactuated law with that ua_law
            names |= {a for aliases in reg.field("ua_law").enums for a in aliases}
        if not isinstance(v, str) or v not in names:
            return f"expected one of {', '.join(sorted(names))}, got {v!r}"
        return None
    if f.kind == "bool" and f.key != "wheel_disabled":
        return None if isinstance(v, bool) else f"expected true or false, got {v!r}"
    if f.key == "wheel_disabled" or (f.kind == "int" and f.name == f.key):
        # a wheel index, or an integer stored as given
        return None if isinstance(v, int) and not isinstance(v, bool) else f"expected an integer, got {v!r}"
    a = dists.numeric(v)
    if a is None:
        return f"expected a number{' or an array of numbers' if f.count > 1 else ''}, got {v!r}"
    if f.count == 1 and a.ndim > 0:
        return f"expected a number (the field has 1 element), got {v!r}"
    return None


class _Loader:
    def __init__(self, path: Path, registry: fswtable.Registry | None) -> None:
        self.path = path
        self._registry = registry
        self.scenario_name = ""

    def error(self, where: str, what: str) -> CampaignError:
        text = f"{self.path}: {where}: {what}"
        return CampaignError(" ".join(text.split("\n")))

    def registry(self, key: str) -> fswtable.Registry:
        if self._registry is None:
            try:
                self._registry = fswtable.registry()
            except Exception as exc:  # noqa: BLE001 - no build, tool failure: the message says which
                raise self.error(f"[disperse] {key!r}", "the key is not in the scenario, and checking it against the "
                                 f"FSW table registry needs the build's adcs_table_tool: {exc}") from None
        return self._registry

    def read(self) -> dict[str, Any]:
        try:
            with open(self.path, "rb") as f:
                return tomllib.load(f)
        except OSError as exc:
            raise CampaignError(f"{self.path}: cannot read the campaign file: {exc.strerror or exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise CampaignError(f"{self.path}: not TOML: {exc}") from None

    def count(self, where: str, v: Any, lo: int, hi: int) -> int:
        if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
            raise self.error(where, f"expected an integer in [{lo}, {hi}], got {v!r}")
        return v

    def disperse_entries(self, table: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
        """(key, inline table) of every entry, dotted bare keys joined."""
        out: list[tuple[str, Any]] = []
        for k, v in table.items():
            key = f"{prefix}.{k}" if prefix else k
            if isinstance(v, dict) and "dist" not in v and v and all(isinstance(x, dict) for x in v.values()):
                out += self.disperse_entries(v, key)
            else:
                out.append((key, v))
        return out

    def dispersion(self, key: str, entry: Any, doc: dict[str, Any], view: dict[str, Any]) -> Dispersion:
        where = f"[disperse] {key!r}"
        try:
            path = scn.parse_key(key)
        except scn.OverrideError as exc:
            raise self.error(where, str(exc).split(": ", 1)[-1]) from None
        key = scn.format_path(path)
        where = f"[disperse] {key!r}"
        if not isinstance(entry, dict) or not isinstance(entry.get("dist"), str):
            raise self.error(where, f'expected an inline table {{ dist = "NAME", ... }}, got {entry!r} '
                                    f"(distributions: {', '.join(dists.DISTRIBUTIONS)})")
        name = entry["dist"]
        if name not in dists.DISTRIBUTIONS:
            raise self.error(where, f"unknown distribution {name!r} (distributions: {', '.join(dists.DISTRIBUTIONS)})")
        params = {k: v for k, v in entry.items() if k != "dist"}
        if path[0] == "meta":
            raise self.error(where, "[meta] is not dispersed (a case's [meta] records where it came from)")
        if ("simulation", "seed")[:len(path)] == path:
            raise self.error(where, "simulation.seed is not dispersed: every case has its own, made from the "
                                    "campaign seed")
        parent = _whole_value_parent(path)
        if parent is not None:
            raise self.error(where, f"an element of {parent}, which the loader checks (and normalises) as a whole: "
                                    f"disperse {parent} itself")
        if (name == "wheel_failure") != (key == dists.WHEEL_FAILURE_KEY):
            raise self.error(where, "wheel_failure is for the key faults.wheel only" if name == "wheel_failure"
                             else "faults.wheel takes the distribution wheel_failure only")
        if dists.QUATERNION_KEYS.fullmatch(key) and name not in QUATERNION_DISTS:
            raise self.error(where, f"{name} would not keep the quaternion unit: use {', '.join(QUATERNION_DISTS)}")
        if dists.INERTIA_KEYS.fullmatch(key) and name not in INERTIA_DISTS:
            raise self.error(where, f"{name} would not keep the inertia symmetric and physical: use "
                                    f"{' or '.join(INERTIA_DISTS)}")
        found, nominal = lookup(view, path)
        field: fswtable.Field | None = None
        if not found:
            if key == dists.WHEEL_FAILURE_KEY:
                pass
            elif len(path) == 2 and path[0] == "fsw" and path[1] != "model" and isinstance(path[1], str):
                reg = self.registry(key)
                field = _fsw_field(reg, path[1])
                if field is None:
                    raise self.error(where, f"not in the scenario {self.scenario_name}, and {path[1]!r} is not a key "
                                            "of the FSW table registry")
            else:
                raise self.error(where, f"not in the scenario {self.scenario_name}{self._missing_hint(view, path)}")
        dist = dists.get(name, key)
        try:
            dist.validate(params, nominal, scenario=doc)
        except ValueError as exc:
            raise self.error(where, str(exc)) from None
        if field is not None:
            self.check_field(where, field, self.registry(key), name, params, str(path[1]))
        return Dispersion(key=key, dist=name, params=dist.defaults(params, nominal, doc))

    def check_field(self, where: str, f: fswtable.Field, reg: fswtable.Registry, name: str,
                    params: Mapping[str, Any], key: str) -> None:
        if name == "choice":
            for i, v in enumerate(params["values"]):
                why = _field_value_error(f, v, reg, key)
                if why is not None:
                    raise self.error(where, f"choice: values[{i}]: fsw.{key} ({f.kind} table field {f.name}): {why}")
            return
        if f.kind in ("enum", "bool") or f.key == "wheel_disabled" or (f.kind == "int" and f.name == f.key):
            takes = {"enum": "value names", "bool": "true or false"}.get(f.kind, "integers")
            if f.key == "wheel_disabled":
                takes = "a wheel index"
            raise self.error(where, f"{name} gives floats; fsw.{key} ({f.kind} table field {f.name}) takes "
                                    f"{takes}: use choice")
        if name == "uniform_rotation" and f.count != 4:
            raise self.error(where, f"uniform_rotation gives a quaternion; fsw.{key} has {f.count} element(s)")
        if f.count == 1 and name in ("uniform_ball", "uniform_rotation"):
            raise self.error(where, f"{name} gives a vector; fsw.{key} has 1 element")
        if f.count == 1 and name in ("uniform", "normal"):
            shape_of = [params[p] for p in ("low", "high", "mean") if p in params]
            if any(isinstance(v, list) for v in shape_of):
                raise self.error(where, f"{name} gives an array; fsw.{key} has 1 element")

    @staticmethod
    def _missing_hint(view: dict[str, Any], path: tuple[scn.Segment, ...]) -> str:
        for n in range(len(path), 0, -1):
            found, v = lookup(view, path[:n - 1])
            if found:
                where = scn.format_path(path[:n - 1]) or "the scenario"
                seg = path[n - 1]
                if isinstance(seg, int):
                    size = f"{len(v)} element(s)" if isinstance(v, list) else f"{dists.describe(v)}, not an array"
                    return f" ({where} has {size})"
                if isinstance(v, dict):
                    return f" ({where} has no key {seg!r})"
                return f" ({where} is {dists.describe(v)}, not a table)"
        return ""


def load(path: str | Path, *, cases: int | None = None, seed: int | None = None,
         registry: fswtable.Registry | None = None) -> Campaign:
    """The campaign of the file at path, validated; cases and seed (the --cases / --seed options) override the
    file's. registry: the FSW table registry used to check ``fsw.*`` keys the scenario does not set (default:
    the build's, read only when such a key is dispersed). CampaignError for every problem."""
    path = Path(path).absolute()
    ld = _Loader(path, registry)
    doc = ld.read()
    unknown = [k for k in doc if k not in TOP_TABLES]
    if unknown:
        tables = ", ".join(f"[{t}]" for t in TOP_TABLES)
        raise ld.error(f"[{unknown[0]}]", f"unknown table or key (a campaign has {tables})")
    for t in TOP_TABLES:
        if t in doc and not isinstance(doc[t], dict):
            raise ld.error(t, f"expected a table [{t}], got {dists.describe(doc[t])}")
    camp: dict[str, Any] = doc.get("campaign", {})
    if "campaign" not in doc:
        raise ld.error("[campaign]", "missing (it names the scenario, the number of cases and the seed)")
    bad = [k for k in camp if k not in CAMPAIGN_KEYS]
    if bad:
        raise ld.error(f"[campaign] {bad[0]}", f"unknown key (keys: {', '.join(CAMPAIGN_KEYS)})")

    if "scenario" not in camp:
        raise ld.error("[campaign] scenario", "missing: the nominal scenario file (relative to the campaign file)")
    if not isinstance(camp["scenario"], str) or not camp["scenario"]:
        raise ld.error("[campaign] scenario", f"expected a file name, got {camp['scenario']!r}")
    scenario = (path.parent / camp["scenario"]).resolve()
    if not scenario.is_file():
        raise ld.error("[campaign] scenario", f"{scenario} does not exist")
    try:
        nominal = scn.load(scenario)
    except (ValueError, OSError) as exc:
        raise ld.error("[campaign] scenario", str(exc)) from None
    ld.scenario_name = scenario.name

    if cases is not None:
        n = ld.count("--cases", cases, 1, MAX_CASES)
    elif "cases" not in camp:
        raise ld.error("[campaign] cases", "missing: the number of cases (or --cases)")
    else:
        n = ld.count("[campaign] cases", camp["cases"], 1, MAX_CASES)
    if seed is not None:
        s = ld.count("--seed", seed, 0, SEED_LIMIT - 1)
    elif "seed" not in camp:
        raise ld.error("[campaign] seed", "missing: the campaign seed, every case's numbers come from it (or --seed)")
    else:
        s = ld.count("[campaign] seed", camp["seed"], 0, SEED_LIMIT - 1)

    view = nominal_view(nominal)
    out: list[Dispersion] = []
    for key, entry in ld.disperse_entries(doc.get("disperse", {})):
        d = ld.dispersion(key, entry, nominal, view)
        for other in out:
            p, q = d.path, other.path
            if p == q:
                raise ld.error(f"[disperse] {d.key!r}", "dispersed twice")
            if p[:len(q)] == q or q[:len(p)] == p:
                raise ld.error(f"[disperse] {d.key!r}", f"overlaps the dispersed key {other.key!r} (one is inside "
                                                         "the other)")
        out.append(d)
    return Campaign(path=path, scenario=scenario, cases=n, seed=s, dispersions=tuple(out), nominal=nominal)

