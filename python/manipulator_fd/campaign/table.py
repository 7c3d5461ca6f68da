"""The results table: one CSV row per run, sorted by run id, formatted so that the same runs give
the same bytes however and wherever they were computed.

Values are written as: empty for None (a quantity the run has not: the delay of an undetected
fault, the onset of a fault-free run), 1/0 for booleans, ``repr`` for floats (the shortest text
that reads back to the same double), JSON for the set's raw FMU parameters and the model-error
factors.
"""

from __future__ import annotations

import csv
import io
import json
import os

from .spec import ALL_ERROR_PARAMS

SCENARIO_COLUMNS = [
    "run_id", "set", "actuator_observer", "law", "kind", "joint", "size", "size_rel", "onset", "profile", "ramp_time",
    "period", "on_time", "noise_scale", "noise_seed", "model_error", "error_params",
    "plant_index", *[f"{p}_factor[{j}]" for p in ALL_ERROR_PARAMS for j in (1, 2, 3)],
    "amp_scale", "freq_scale", "t_end", "commission", "commission_duration", "commission_laws",
    "commission_threshold_mode", "plant", "fd",
]
RESULT_COLUMNS = [
    "status", "error", "code", "fault", "detected", "correct", "t_detect", "delay", "false_alarm",
    "dtau_error", "fs", "ft", "residual_after", "isolation_delay",
    *[f"{w}_{r}[{j}]" for w in ("before", "after") for r in ("tau", "q") for j in (1, 2, 3)],
    "before_k", "after_k",
    # RMS of dtau_hat[j] over the fault-free part (after t_settle, before the onset): chattering
    # and noise of the actuator observer.
    *[f"dtau_rms[{j}]" for j in (1, 2, 3)],
    # The FD's configuration: commissioned or nominal, its thresholds, the commissioning's noise
    # seed and the largest relative error of an identified base parameter against the plant's.
    "commissioned", *[f"T_tau[{j}]" for j in (1, 2, 3)], *[f"T_q[{j}]" for j in (1, 2, 3)],
    "commission_seed", "ident_err",
]
COLUMNS = SCENARIO_COLUMNS + RESULT_COLUMNS
#: The file in the output folder.
FILENAME = "results.csv"


def fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(float(v))  # numpy floats print as np.float64(...)
    if isinstance(v, str):
        return " ".join(v.split("\n"))
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True, separators=(",", ":")) if v else ""
    return str(v)


def make_row(sc: dict, result: dict) -> dict[str, str]:
    """The formatted row of a scenario and its result columns."""
    values = {k: v for k, v in sc.items() if k != "factors"}
    for p in ALL_ERROR_PARAMS:
        for j in (1, 2, 3):
            values[f"{p}_factor[{j}]"] = sc["factors"][p][j - 1] if p in sc["factors"] else None
    values.update(result)
    return {c: fmt(values.get(c)) for c in COLUMNS}


def _line(row: dict[str, str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([row[c] for c in COLUMNS])
    return buf.getvalue()


def header() -> str:
    return _line({c: c for c in COLUMNS})


def read(path: str) -> dict[str, dict[str, str]]:
    """Rows by run id of an existing table (complete lines only: a line cut by a crash while it
    was appended is dropped, so its run counts as missing). Raises ValueError for another layout."""
    if not os.path.exists(path):
        return {}
    with open(path, newline="") as f:
        text = f.read()
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return {}
    if rows[0] != COLUMNS:
        raise ValueError(f"{path}: not a results table of this version (columns differ)")
    return {r[0]: dict(zip(COLUMNS, r)) for r in rows[1:] if len(r) == len(COLUMNS) and r[COLUMNS.index("status")]}


class Appender:
    """Appends each finished row at once (flushed), so an interrupted campaign keeps its runs."""

    def __init__(self, path: str, fresh: bool):
        new = fresh or not os.path.exists(path) or os.path.getsize(path) == 0
        if not new:
            with open(path, "rb+") as f:  # drop a line cut by a crash before appending
                data = f.read()
                f.truncate(data.rfind(b"\n") + 1)
        self.f = open(path, "w" if new else "a", newline="")
        if new:
            self.f.write(header())
        self.f.flush()

    def append(self, row: dict[str, str]):
        self.f.write(_line(row))
        self.f.flush()

    def close(self):
        self.f.close()


def write_sorted(path: str, rows: dict[str, dict[str, str]]):
    """Rewrite the table with its rows sorted by run id (atomically)."""
    tmp = f"{path}.tmp"
    with open(tmp, "w", newline="") as f:
        f.write(header())
        for rid in sorted(rows):
            f.write(_line(rows[rid]))
    os.replace(tmp, path)
