"""Campaign description (TOML) -> a deterministic list of scenarios, each with a stable run id.

A campaign file has a ``[campaign]`` table (``name``, ``seed``, ``run_timeout``: the per-run time
limit in seconds, and defaults for every set of ``law`` and any scenario parameter, e.g.
``t_end``) and one or more ``[[set]]`` tables. In a set every scenario parameter (see ``PARAMETERS``) is given as

- a scalar: fixed;
- a list: a grid axis (the set is the product of its axes);
- ``{min = a, max = b, num = n}``: a grid axis of n evenly spaced values;
- ``{min = a, max = b}``: drawn uniformly per scenario;
- ``{choice = [...]}`` (optionally ``weights = [...]``): drawn from the list per scenario;
- for ``noise_seed`` also ``"random"``: an integer drawn per scenario.

``runs = R`` repeats every grid point R times with fresh draws. ``law`` is always crossed and never
drawn: each scenario runs with every listed law on the same plant, noise and fault (paired
comparisons of the laws). ``plant = {...}`` and ``fd = {...}`` pass raw FMU parameters through
(in ``[campaign]``: for every set, a set's own on top).

The diagnoser (issue 14) is crossed the same way: ``actuator_observer`` (1 or "uio": the paper's
UIO (4) with ``law``, the default; 2 or "momentum": the generalized-momentum observer, the GOS
keeping ``law``), a scalar or a list, is crossed with ``law``; or ``diagnosers = [[observer, law],
...]`` lists the pairs to run (e.g. the momentum observer with one GOS law only), instead of
``law`` and ``actuator_observer``. Every pair of a scenario sees the same draws (plant, noise,
fault, onset): the pairs consume no random number.

Every random choice of scenario r of grid point g in set s comes from
``numpy.random.default_rng([campaign seed, s, g, r])`` in a fixed order (the drawn parameters in
``PARAMETERS`` order, then the noise seed, then the model-error factors: three per parameter of
``error_params``, in its order), so the list is identical on every machine. The run id is a hash of
the scenario's parameters; identical scenarios (e.g. a fault-free run crossed with joints) are
merged.

The plant's model error: ``model_error = x`` multiplies each of the parameters named by
``error_params`` on every joint by an independent factor 1 + U(-x, x):

- ``error_params = "default"``: m, I, Jm, Fv (``calibrate.ERROR_PARAMS``, as ``calibrate.py``);
- ``error_params = "all"``: m, lc, I, Jm, Fv, Fc (``identify.DRAWN``, as ``identify.drawn_plant``).

Commissioning (issue 13): with ``commission = true`` the task first records
``commission_duration`` seconds (default ``identify.EXCITATION_DURATION``, 60 s) of the same
drawn plant, fault-free, on its excitation trajectory (``trajectory = 2``) with its noise x
``noise_scale`` and a noise seed of its own derived from the plant (``task.commission_key``),
commissions the FD on that log (``commission.commission``, by default law None: one threshold set for both
laws) and diagnoses with the commissioned start values, the set's raw ``fd = {...}`` on top. Both
laws of a scenario share the plant, so its commissioning is done once (``task.commissioned``).

``commission_laws = "own"`` commissions every (observer, law) pair on its own (the thresholds of
the scenario's law, ``commission --law``); the default ``"both"`` gives one threshold set for both
laws per observer, as before. Each observer is always commissioned on its own (its own T_tau; the
same log of the plant for every observer and law: the log's noise seed comes from the plant only).

A pool of plants (``plants = K``, in a set or in ``[campaign]``): the model-error factors of draw
n = g R + r of a set are those of plant n mod K, drawn from ``numpy.random.default_rng([campaign
seed, POOL_TAG, n mod K])`` (three per parameter of ``error_params``), so every set with the same
K, ``model_error`` and ``error_params`` draws from the same K plants, and a commissioned campaign
commissions K plants (per observer), not one per scenario. The scenario's ``plant_index`` is
n mod K; the other draws (noise seed, fault, onset) stay the scenario's own.

The keys ``error_params``, ``commission``, ``commission_duration``, ``commission_laws``,
``commission_threshold_mode``, ``actuator_observer`` and ``plant_index`` enter the run id only
when they differ from ``NEUTRAL`` (their values in a file that does not use them), so the files
written before they existed keep their run ids.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from dataclasses import dataclass

import numpy as np

from ..calibrate import ERROR_PARAMS
from ..identify import DRAWN, EXCITATION_DURATION
from ..scenarios import LAWS, PAPER, T_END, T_FAULT

KINDS = ("none", "actuator", "sensor")
PROFILES = {"step": 1, "ramp": 2, "intermittent": 3}

#: The paper's fault of each (kind, joint): N.m for actuators, degrees for sensors (size_rel = 1).
PAPER_SIZE = {(sc.kind, sc.joint): (sc.value if sc.kind == "actuator" else math.degrees(sc.value)) for sc in PAPER}

#: Scenario parameters with their defaults, in the order they are drawn.
PARAMETERS = {
    "kind": "none",          # none / actuator / sensor
    "joint": 1,              # 1..3
    "size": None,            # signed fault size: N.m (actuator) or deg (sensor); or
    "size_rel": 1.0,         # ... the size as a multiple of the paper's fault on that kind and joint
    "sign": 1,               # multiplies the size (e.g. {choice = [-1, 1]})
    "onset": T_FAULT,        # fault time [s]
    "profile": "step",       # step / ramp / intermittent
    "ramp_time": 0.5,        # [s], profile ramp
    "period": 1.0,           # [s], profile intermittent
    "on_time": 0.5,          # [s] on in every period, profile intermittent
    "noise_scale": 1.0,      # x the plant's default measurement noise std
    "noise_seed": 1,         # plant noise seed, or "random"
    "model_error": 0.0,      # x: the error_params of the plant each x (1 + U(-x, x)), independent draws
    "amp_scale": 1.0,        # x the plant's reference amplitudes q_amp
    "freq_scale": 1.0,       # x the plant's reference frequencies q_freq
    "t_end": T_END,          # simulated time [s]
    # Last, so that files without them draw as before.
    "error_params": "default",  # which plant parameters model_error draws: a key of ERROR_SETS
    "commission": False,     # commission the FD on a fault-free excitation log of the plant first
    "commission_duration": EXCITATION_DURATION,  # [s] of that log
    "commission_laws": "both",  # "both": one threshold set for both laws; "own": per (observer, law)
    "commission_threshold_mode": 1,  # the commissioned thresholds: 1 fixed (commission's default), 2 follow the configuration
}
#: The plant parameters each value of ``error_params`` draws, in their draw order.
ERROR_SETS = {"default": tuple(ERROR_PARAMS), "all": tuple(DRAWN)}
#: Every parameter a model error can draw (the factor columns of the table).
ALL_ERROR_PARAMS = tuple(DRAWN)
#: Values of the keys added after the first campaigns, in a scenario that does not use them: left
#: out of the run id (the run ids of older files stay the same).
NEUTRAL = {"error_params": "default", "commission": False, "commission_duration": None, "commission_laws": "both",
           "commission_threshold_mode": 2, "actuator_observer": 1, "plant_index": None}
#: Keys of a set that are not scenario parameters (``law``, ``actuator_observer``, ``diagnosers``
#: are crossed, ``plants`` sizes the pool).
SET_KEYS = {"name", "runs", "law", "actuator_observer", "diagnosers", "plants", "plant", "fd"}
#: Values of ``actuator_observer``: the FMU's codes, by name or as the code itself.
OBSERVERS = {"uio": 1, "momentum": 2}
#: Entropy word of the plant pool's generators (the scenarios' have four words, these three).
POOL_TAG = 0x706F6F6C
#: Drawn times are rounded to the plant's 1 ms sample, drawn sizes to 1e-3 N.m or deg.
ROUND = {"onset": 3, "ramp_time": 3, "period": 3, "on_time": 3, "size": 3, "t_end": 3}


class CampaignError(ValueError):
    """A campaign file that cannot be expanded."""


@dataclass(frozen=True)
class Campaign:
    name: str
    seed: int
    scenarios: list[dict]
    #: Scenarios dropped because an identical one came first.
    merged: int = 0
    #: The per-run time limit [s] of the file's [campaign] table (None: the runner's default).
    run_timeout: float | None = None


def load(path: str) -> Campaign:
    """Read and expand a campaign file."""
    with open(path, "rb") as f:
        return expand(tomllib.load(f))


def _is_range(v) -> bool:
    return isinstance(v, dict) and "min" in v and "max" in v


def _axis(name, v):
    """The grid values of a parameter, or None if it is fixed or drawn."""
    if isinstance(v, list):
        if not v:
            raise CampaignError(f"{name}: empty list")
        return v
    if _is_range(v) and "num" in v:
        return [float(x) for x in np.linspace(v["min"], v["max"], int(v["num"]))]
    return None


def _draw(name, v, rng):
    if _is_range(v):
        x = float(rng.uniform(v["min"], v["max"]))
        return round(x, ROUND[name]) if name in ROUND else x
    if isinstance(v, dict) and "choice" in v:
        w = v.get("weights")
        p = None if w is None else np.asarray(w, float) / np.sum(w)
        x = v["choice"][int(rng.choice(len(v["choice"]), p=p))]
        return x
    raise CampaignError(f"{name}: cannot draw from {v!r}")


def _check(sc: dict) -> None:
    if sc["kind"] not in KINDS:
        raise CampaignError(f"kind = {sc['kind']!r}: one of {KINDS}")
    if sc["kind"] != "none" and sc["profile"] not in PROFILES:
        raise CampaignError(f"profile = {sc['profile']!r}: one of {tuple(PROFILES)}")
    if sc["law"] not in LAWS:
        raise CampaignError(f"law = {sc['law']!r}: one of {tuple(LAWS)}")
    if sc["error_params"] not in ERROR_SETS:
        raise CampaignError(f"error_params = {sc['error_params']!r}: one of {tuple(ERROR_SETS)}")
    if not isinstance(sc["commission"], bool):
        raise CampaignError(f"commission = {sc['commission']!r}: true or false")
    d = sc["commission_duration"]
    if sc["commission"] and not (type(d) in (int, float) and 0 < d < math.inf):
        raise CampaignError(f"commission_duration = {d!r}: a time in seconds > 0")
    if sc["commission_laws"] not in ("both", "own"):
        raise CampaignError(f"commission_laws = {sc['commission_laws']!r}: \"both\" or \"own\"")
    if sc["commission_threshold_mode"] not in (1, 2):
        raise CampaignError(f"commission_threshold_mode = {sc['commission_threshold_mode']!r}: 1 or 2")


def observer_code(v) -> int:
    """The FMU's ``actuator_observer`` of a campaign value: 1, 2, "uio" or "momentum"."""
    code = OBSERVERS.get(v, v) if isinstance(v, str) else v
    if type(code) is not int or code not in OBSERVERS.values():
        raise CampaignError(f"actuator_observer = {v!r}: one of 1, 2, {', '.join(map(repr, OBSERVERS))}")
    return code


def diagnosers(spec: dict, head: dict, where: str) -> list[tuple[int, str]]:
    """The (actuator_observer, law) pairs a set runs, in file order: its ``diagnosers``, else
    ``actuator_observer`` crossed with ``law`` (the set's, else the campaign's, else all laws
    with the UIO)."""
    def get(key, default):
        return spec[key] if key in spec else head.get(key, default)

    def as_list(v):
        return v if isinstance(v, list) else [v]

    pairs = get("diagnosers", None)
    if pairs is not None:
        if any(k in d for d in (spec, head if "diagnosers" in head else {}) for k in ("law", "actuator_observer")):
            raise CampaignError(f"{where}: give diagnosers, or law and actuator_observer, not both")
        if not isinstance(pairs, list) or not pairs or not all(isinstance(p, list) and len(p) == 2 for p in pairs):
            raise CampaignError(f"{where}: diagnosers = {pairs!r}: a list of [observer, law] pairs")
        out = [(observer_code(o), law) for o, law in pairs]
    else:
        out = [(observer_code(o), law) for o in as_list(get("actuator_observer", 1)) for law in as_list(get("law", list(LAWS)))]
    if len(set(out)) != len(out):
        raise CampaignError(f"{where}: a diagnoser listed twice in {out}")
    return out


FLOATS = ("size", "size_rel", "onset", "ramp_time", "period", "on_time", "noise_scale", "model_error",
          "amp_scale", "freq_scale", "t_end", "commission_duration")


def normalise(sc: dict) -> dict:
    """Resolve the size, make numbers floats (4 and 4.0 are one run) and drop what the kind and
    profile do not use, so equal runs are equal."""
    sc = {k: (float(v) if k in FLOATS and v is not None else v) for k, v in sc.items()}
    sc["noise_seed"] = int(sc["noise_seed"])
    if not sc["model_error"]:
        sc["error_params"] = NEUTRAL["error_params"]
    if not sc["commission"]:
        sc["commission_duration"] = None
        sc["commission_laws"] = NEUTRAL["commission_laws"]
        sc["commission_threshold_mode"] = NEUTRAL["commission_threshold_mode"]
    if sc["kind"] == "none":
        for k in ("joint", "size", "size_rel", "sign", "onset", "profile", "ramp_time", "period", "on_time"):
            sc[k] = None
        return sc
    sc["joint"] = int(sc["joint"])
    if sc["joint"] not in (1, 2, 3):
        raise CampaignError(f"joint = {sc['joint']}: 1, 2 or 3")
    paper = PAPER_SIZE[(sc["kind"], sc["joint"])]
    if sc["size"] is None:
        sc["size"] = round(float(sc["size_rel"]) * paper * sc["sign"], ROUND["size"])
    else:
        sc["size"] = float(sc["size"]) * sc["sign"]
    sc["size_rel"] = round(sc["size"] / paper, 6)
    sc["sign"] = None
    if sc["profile"] != "ramp":
        sc["ramp_time"] = None
    if sc["profile"] != "intermittent":
        sc["period"] = sc["on_time"] = None
    return sc


def run_id(sc: dict) -> str:
    """A stable id: the first 12 hex digits of the SHA-256 of the scenario's canonical JSON."""
    key = {k: v for k, v in sc.items() if k not in ("run_id", "set") and not (k in NEUTRAL and v == NEUTRAL[k])}
    text = json.dumps(key, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def expand(doc: dict) -> Campaign:
    """The campaign document (parsed TOML) as a list of scenario dicts, in file order."""
    head = doc.get("campaign", {})
    unknown = (set(head) - {"name", "seed", "law", "actuator_observer", "diagnosers", "plants", "plant", "fd", "run_timeout"}
               - set(PARAMETERS))
    if unknown:
        raise CampaignError(f"[campaign]: unknown keys {sorted(unknown)}")
    run_timeout = head.get("run_timeout")
    if run_timeout is not None and not (type(run_timeout) in (int, float) and 0 < run_timeout < math.inf):
        raise CampaignError(f"[campaign]: run_timeout = {run_timeout!r}: a time in seconds > 0")
    unknown = set(doc) - {"campaign", "set"}
    if unknown:
        raise CampaignError(f"unknown tables {sorted(unknown)}")
    seed = int(head.get("seed", 0))
    defaults = {**PARAMETERS, **{k: v for k, v in head.items() if k in PARAMETERS}}
    sets = doc.get("set", [])
    if not sets:
        raise CampaignError("no [[set]] in the campaign")
    out, seen, merged = [], set(), 0
    for s, spec in enumerate(sets):
        unknown = set(spec) - SET_KEYS - set(PARAMETERS)
        if unknown:
            raise CampaignError(f"set {s + 1}: unknown keys {sorted(unknown)}")
        if "size" in spec and "size_rel" in spec:
            raise CampaignError(f"set {s + 1}: give size or size_rel, not both")
        params = {**defaults, **{k: v for k, v in spec.items() if k in PARAMETERS}}
        if "size" in spec:
            params["size_rel"] = None
        pairs = diagnosers(spec, head, f"set {s + 1}")
        pool = spec.get("plants", head.get("plants"))
        if pool is not None and not (type(pool) is int and pool > 0):
            raise CampaignError(f"set {s + 1}: plants = {pool!r}: a number of plants > 0")
        axes = {k: a for k, v in params.items() if (a := _axis(k, v)) is not None}
        runs = int(spec.get("runs", 1))
        extra = {k: {**head.get(k, {}), **spec.get(k, {})} for k in ("plant", "fd")}
        for g, point in enumerate(itertools.product(*axes.values())):
            for r in range(runs):
                rng = np.random.default_rng([seed, s, g, r])
                sc = dict(params)
                sc.update(zip(axes, point))
                for k, v in params.items():
                    if k not in axes and (_is_range(v) or (isinstance(v, dict) and "choice" in v)):
                        sc[k] = _draw(k, v, rng)
                if sc["noise_seed"] == "random":
                    sc["noise_seed"] = int(rng.integers(1, 2**31 - 1))
                x = float(sc["model_error"])
                for _, law in pairs:
                    _check({**sc, "law": law})
                names = ERROR_SETS[sc["error_params"]]
                index = None if pool is None else (g * runs + r) % pool
                source = rng if index is None else np.random.default_rng([seed, POOL_TAG, index])
                factors = {p: [float(f) for f in 1 + source.uniform(-x, x, 3)] for p in names} if x > 0 else {}
                for observer, law in pairs:
                    row = normalise({**sc, "law": law, "actuator_observer": observer, "plant_index": index})
                    row["factors"] = factors
                    row.update(extra)
                    rid = run_id(row)
                    if rid in seen:
                        merged += 1
                        continue
                    seen.add(rid)
                    out.append({"run_id": rid, "set": spec.get("name", f"set{s + 1}"), **row})
    return Campaign(name=head.get("name", "campaign"), seed=seed, scenarios=out, merged=merged,
                    run_timeout=None if run_timeout is None else float(run_timeout))
