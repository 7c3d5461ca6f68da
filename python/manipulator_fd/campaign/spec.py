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
comparisons of the laws). ``plant = {...}`` and ``fd = {...}`` pass raw FMU parameters through.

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
commissions the FD on that log (``commission.commission``, law None: one threshold set for both
laws) and diagnoses with the commissioned start values, the set's raw ``fd = {...}`` on top. Both
laws of a scenario share the plant, so its commissioning is done once (``task.commissioned``).

The three keys ``error_params``, ``commission``, ``commission_duration`` enter the run id only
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
}
#: The plant parameters each value of ``error_params`` draws, in their draw order.
ERROR_SETS = {"default": tuple(ERROR_PARAMS), "all": tuple(DRAWN)}
#: Every parameter a model error can draw (the factor columns of the table).
ALL_ERROR_PARAMS = tuple(DRAWN)
#: Values of the keys added after the first campaigns, in a scenario that does not use them: left
#: out of the run id (the run ids of older files stay the same).
NEUTRAL = {"error_params": "default", "commission": False, "commission_duration": None}
#: Keys of a set that are not scenario parameters.
SET_KEYS = {"name", "runs", "law", "plant", "fd"}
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
    unknown = set(head) - {"name", "seed", "law", "run_timeout"} - set(PARAMETERS)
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
        laws = spec.get("law", head.get("law", list(LAWS)))
        laws = laws if isinstance(laws, list) else [laws]
        axes = {k: a for k, v in params.items() if (a := _axis(k, v)) is not None}
        runs = int(spec.get("runs", 1))
        extra = {"plant": dict(spec.get("plant", {})), "fd": dict(spec.get("fd", {}))}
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
                for law in laws:
                    _check({**sc, "law": law})
                names = ERROR_SETS[sc["error_params"]]
                factors = {p: [float(f) for f in 1 + rng.uniform(-x, x, 3)] for p in names} if x > 0 else {}
                for law in laws:
                    row = normalise({**sc, "law": law})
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
