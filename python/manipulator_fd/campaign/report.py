"""Summary and plots of a results table.

Rates: a faulty run is *detected* when the FD latched a fault code (``fault`` != 0 at the end),
*correctly isolated* when that code is the injected one and no residual was raised before the
onset (``correct``). The false-alarm rate of fault-free runs counts runs with a residual raised
after t_settle or a latched code. Delays (t_fault - onset) are taken over the detected runs
without an earlier alarm.

The operating curve (threshold sweep) scales both threshold vectors by k (k T_tau, k T_q) and
counts, from the recorded normalised maxima, the fault-free runs that raise a residual somewhere
after t_settle (``before_k`` > k) against the faulty runs that raise one after the onset
(``after_k`` > k). What it approximates: (1) the latch is not re-run, so "detected" on the curve
means "a residual raised after the onset", not "a code latched", and no minimum evidence
(t_confirm) is asked; (2) for the sensor residual it counts a run as raising for every k below
the largest scale at which it raises one (exact for the actuator residuals; for r_q a larger k
can make observer i quiet (20) and so raise r_q,i, a non-monotone effect the curve ignores);
(3) the runs are not re-simulated, which is exact since the thresholds act on the flags only.
At k = 1 the counts are those of the residual flags the FD computed (tests/python/test_campaign.py
checks this).

Runs are grouped by *diagnoser*: the law for the paper's UIO (so the tables of a campaign without
the momentum observer read as before), "momentum (GOS <law>)" for ``actuator_observer`` = 2. A
campaign with the momentum observer also gets the section "Actuator observers compared"
(``comparison``): per diagnoser, kind and joint the detection and correct-isolation rates, the
smallest step (× the paper's size) from which every larger one of the sweep is correctly isolated
in >= 95 % of runs, delays, Δτ̂'s steady-state error, and fault-free the false alarms and the RMS of
Δτ̂ (``dtau_rms``, over every run's fault-free part).
"""

from __future__ import annotations

import math
import os
from collections import defaultdict

import numpy as np

from ..scenarios import LAWS

#: Bins of |size_rel| (multiples of the paper's fault on that kind and joint).
SIZE_BINS = [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, math.inf]
#: Bin edges of |size_rel| in the detection-rate plot: around 0.1, 0.2, ..., 1.0, 1.25, 1.5, 2.
PLOT_EDGES = [0.05 + 0.1 * i for i in range(10)] + [1.125, 1.375, 1.75, 2.5]
#: Threshold scale factors of the operating curve: 0.25 x 2^(n/8), n = 0..40 (k = 1 at n = 16).
K_SWEEP = np.round(np.geomspace(0.25, 8.0, 41), 4)


#: Share of runs a size must be correctly isolated in to count as isolated (comparison table).
ISOLATED_SHARE = 0.95


def _num(s):
    return None if s == "" else float(s)


def diagnoser(observer: int | None, law: str) -> str:
    """The label of an (actuator_observer, law) pair: the law for the UIO (1, or a table without
    the column), "momentum (GOS <law>)" for the generalized-momentum observer (2)."""
    return law if observer in (None, 1) else f"momentum (GOS {law})"


def diagnosers(recs) -> list[str]:
    """The diagnosers of `recs` in a fixed order: the UIO's laws, then the momentum observer's."""
    order = [diagnoser(o, law) for o in (1, 2) for law in LAWS]
    present = {r["diagnoser"] for r in recs}
    return [d for d in order if d in present]


def parse(rows: dict[str, dict[str, str]]) -> list[dict]:
    """Typed records of the table's rows (floats, ints, bools; None for empty)."""
    out = []
    for r in rows.values():
        d = dict(r)
        for k in ("joint", "code", "fault", "noise_seed", "actuator_observer", "plant_index"):
            d[k] = None if r.get(k, "") == "" else int(r[k])
        d["diagnoser"] = diagnoser(d["actuator_observer"], r["law"])
        for k in ("detected", "correct", "false_alarm", "residual_after", "commissioned", "commission"):
            d[k] = None if r[k] == "" else r[k] == "1"
        for k in ("size", "size_rel", "onset", "t_detect", "delay", "isolation_delay", "dtau_error", "fs", "ft", "before_k", "after_k",
                  "model_error", "noise_scale", "amp_scale", "freq_scale", "ramp_time", "ident_err",
                  *[f"T_tau[{j}]" for j in (1, 2, 3)], *[f"T_q[{j}]" for j in (1, 2, 3)],
                  *[f"dtau_rms[{j}]" for j in (1, 2, 3)], *[f"before_tau[{j}]" for j in (1, 2, 3)]):
            d[k] = _num(r.get(k, ""))
        out.append(d)
    return out


def size_bin(rel: float) -> int:
    """Index b of the bin SIZE_BINS[b] < |rel| <= SIZE_BINS[b + 1] (the paper's size is in 0.75–1)."""
    return max(int(np.searchsorted(SIZE_BINS, abs(rel), side="left")) - 1, 0)


def _bin_label(b: int) -> str:
    lo, hi = SIZE_BINS[b], SIZE_BINS[b + 1]
    return f"> {lo:g}" if math.isinf(hi) else f"{lo:g}–{hi:g}"


def _pct(n, d):
    return "–" if d == 0 else f"{100 * n / d:.0f} % ({n}/{d})"


def _percentiles(xs):
    if not xs:
        return "–", "–", "–"
    p = np.percentile(np.asarray(xs) * 1e3, [50, 90, 99])
    return tuple(f"{v:.0f}" for v in p)


def operating_curve(recs) -> tuple[np.ndarray, np.ndarray, dict]:
    """(false-alarm rate, detection rate) per diagnoser over K_SWEEP: {diagnoser: (fa, det)}."""
    curves = {}
    for law in diagnosers(recs):
        free = [r["before_k"] for r in recs if r["diagnoser"] == law and r["kind"] == "none" and r["before_k"] is not None]
        faulty = [r["after_k"] for r in recs if r["diagnoser"] == law and r["kind"] != "none" and r["after_k"] is not None]
        if not free and not faulty:
            continue
        free, faulty = np.asarray(free), np.asarray(faulty)
        fa = np.array([(free > k).mean() if free.size else np.nan for k in K_SWEEP])
        det = np.array([(faulty > k).mean() if faulty.size else np.nan for k in K_SWEEP])
        curves[law] = (fa, det)
    return K_SWEEP, curves


def _model_error(r) -> str:
    label = f"±{100 * r['model_error']:g} %"
    return label + " (m, lc, I, Jm, Fv, Fc)" if r.get("error_params") == "all" and r["model_error"] else label


def _commissioning(recs) -> list[str]:
    """The commissioned runs: how many, the identification error and the thresholds per plant."""
    asked = [r for r in recs if r.get("commission")]
    if not asked:
        return []
    ok = [r for r in asked if r["status"] == "ok" and r["commissioned"]]
    plants = {r["commission_seed"]: r for r in ok}.values()
    sets = {(r["commission_seed"], r["diagnoser"] if r.get("commission_laws") == "own" else r.get("actuator_observer"))
            for r in ok}
    lines = ["", "## Commissioning", "",
             f"{len(asked)} runs asked for commissioning: {len(ok)} ran commissioned, "
             f"{sum(r['status'] != 'ok' for r in asked)} are error rows (a failed identification among them). "
             f"{len(plants)} plants commissioned (one log each), {len(sets)} threshold sets "
             + ("(one per observer and law)." if any(r.get("commission_laws") == "own" for r in ok)
                else "(one per observer, both laws).")]
    if plants:
        err = np.array([r["ident_err"] for r in plants])
        lines += [f"Largest relative base-parameter error per plant: median {100 * np.median(err):.3f} %, "
                  f"max {100 * err.max():.3f} %.", "", "| threshold | diagnoser | min | median | max |",
                  "|---|---|---|---|---|"]
        for name in [f"T_tau[{j}]" for j in (1, 2, 3)] + [f"T_q[{j}]" for j in (1, 2, 3)]:
            for who in diagnosers(ok):
                v = np.array([r[name] for r in {r["commission_seed"]: r for r in ok if r["diagnoser"] == who}.values()])
                lines.append(f"| {name} | {who} | {v.min():.4g} | {np.median(v):.4g} | {v.max():.4g} |")
    return lines

def size_label(rel: float) -> float:
    """|size_rel| rounded to 0.01 (a sweep's grid values 0.02, 0.1, 0.25, ... stay themselves)."""
    return round(abs(rel), 2)


def smallest_isolated(runs, share: float = ISOLATED_SHARE):
    """The smallest |size_rel| (binned, ``size_label``) from which every larger size of `runs` is
    correctly isolated in at least `share` of its runs: (size, its rate, whether it is the
    smallest size of `runs`: then the limit may lie below), or None if the largest size is not."""
    bins = defaultdict(list)
    for r in runs:
        bins[size_label(r["size_rel"])].append(bool(r["correct"]))
    best = None
    for size in sorted(bins, reverse=True):
        rate = float(np.mean(bins[size]))
        if rate < share:
            break
        best = (size, rate)
    return None if best is None else (*best, best[0] == min(bins))


def _median_p90(xs, scale=1.0, fmt="{:.3g}"):
    if not xs:
        return "–"
    m, p = np.percentile(np.asarray(xs, float) * scale, [50, 90])
    return f"{fmt.format(m)} / {fmt.format(p)}"


def comparison(ok: list[dict]) -> list[str]:
    """The section comparing the actuator observers (issue 14), from the ok rows: faulty runs per
    kind, joint and diagnoser; fault-free behaviour per diagnoser and joint."""
    who = diagnosers(ok)
    faulty = [r for r in ok if r["kind"] != "none"]
    free = [r for r in ok if r["kind"] == "none"]
    lines = ["", "## Actuator observers compared", "",
             "Faulty runs, all profiles. *Smallest step*: the smallest |size| × the paper's fault from which every "
             f"larger step of the sweep is correctly isolated in ≥ {100 * ISOLATED_SHARE:.0f} % of its runs ('–': not "
             "even the largest). Delays of the correctly isolated steps: t_fault (the first residual, often the GOS's) "
             "and the first time the injected code was latched. Δτ̂ error: \\|mean − Δτ\\|/\\|Δτ\\| over the "
             "last second of the actuator steps, median / p90.", "",
             "| kind | joint | diagnoser | runs | detected | correctly isolated | smallest step isolated (rate) | "
             "t_fault − onset p50 / p90 [ms] | code latched − onset p50 / p90 [ms] | Δτ̂ error, steps [%] |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for kind in ("actuator", "sensor"):
        for joint in (1, 2, 3):
            for d in who:
                g = [r for r in faulty if r["kind"] == kind and r["joint"] == joint and r["diagnoser"] == d]
                if not g:
                    continue
                steps = [r for r in g if r["profile"] == "step"]
                small = smallest_isolated(steps) if steps else None
                small = "–" if small is None else f"{'≤ ' if small[2] else ''}{small[0]:g} ({100 * small[1]:.0f} %)"
                delays = [r["delay"] for r in steps if r["correct"] and r["delay"] is not None]
                p = _percentiles(delays)
                latched = _percentiles([r["isolation_delay"] for r in steps if r["correct"]
                                        and r["isolation_delay"] is not None])
                err = [r["dtau_error"] for r in steps if r["dtau_error"] is not None] if kind == "actuator" else []
                lines.append(f"| {kind} | {joint} | {d} | {len(g)} | {_pct(sum(r['detected'] for r in g), len(g))} | "
                             f"{_pct(sum(r['correct'] for r in g), len(g))} | {small} | {p[0]} / {p[1]} | "
                             f"{latched[0]} / {latched[1]} | "
                             f"{_median_p90(err, 100, '{:.1f}')} |")
    lines += ["", "Fault-free: the fault-free runs (false alarm: a residual raised after t_settle or a code latched; "
              "r_tau,j: Δτ̂_j above its threshold), and the RMS of Δτ̂_j over the fault-free part of every run (after "
              "t_settle and before the onset), median / p90 [N·m].", "",
              "| diagnoser | fault-free runs | false alarm | r_tau,1 / 2 / 3 raised | RMS Δτ̂_1 | RMS Δτ̂_2 | RMS Δτ̂_3 |",
              "|---|---|---|---|---|---|---|"]
    for d in who:
        z = [r for r in free if r["diagnoser"] == d]
        raised = " / ".join(str(sum((r[f"before_tau[{j}]"] or 0) > 1.0 for r in z)) for j in (1, 2, 3))
        rms = [_median_p90([r[f"dtau_rms[{j}]"] for r in ok if r["diagnoser"] == d and r[f"dtau_rms[{j}]"] is not None])
               for j in (1, 2, 3)]
        lines.append(f"| {d} | {len(z)} | {_pct(sum(bool(r['false_alarm'] or r['detected']) for r in z), len(z))} | "
                     f"{raised} | {' | '.join(rms)} |")
    return lines


def summary(recs: list[dict], title: str) -> str:
    """The summary as Markdown."""
    ok = [r for r in recs if r["status"] == "ok"]
    err = [r for r in recs if r["status"] != "ok"]
    lines = [f"# Campaign {title}", "", f"{len(recs)} runs: {len(ok)} ok, {len(err)} error.", ""]
    faulty = [r for r in ok if r["kind"] != "none"]
    free = [r for r in ok if r["kind"] == "none"]
    who = "law" if all(r.get("actuator_observer") in (None, 1) for r in recs) else "diagnoser"
    lines += ["## Headline", "", f"| {who} | step faults ≥ the paper's size: detected | correctly isolated | "
              "all faulty runs: detected | correctly isolated | fault-free: false alarm |", "|---|---|---|---|---|---|"]
    for law in diagnosers(ok):
        big = [r for r in faulty if r["diagnoser"] == law and r["profile"] == "step" and abs(r["size_rel"]) >= 1.0 - 1e-9]
        f = [r for r in faulty if r["diagnoser"] == law]
        z = [r for r in free if r["diagnoser"] == law]
        if f or z:
            lines.append(f"| {law} | {_pct(sum(r['detected'] for r in big), len(big))} | {_pct(sum(r['correct'] for r in big), len(big))} | "
                         f"{_pct(sum(r['detected'] for r in f), len(f))} | {_pct(sum(r['correct'] for r in f), len(f))} | "
                         f"{_pct(sum(r['false_alarm'] or r['detected'] for r in z), len(z))} |")
    lines += _commissioning(recs)
    if any(r.get("actuator_observer") == 2 for r in ok):
        lines += comparison(ok)
    lines += ["", f"## Per fault kind, joint and {who}", "",
              f"| kind | joint | {who} | runs | detected | correctly isolated | alarm before onset | delay p50 / p90 / p99 [ms] |",
              "|---|---|---|---|---|---|---|---|"]
    groups = defaultdict(list)
    for r in faulty:
        groups[(r["kind"], r["joint"], r["diagnoser"])].append(r)
    for (kind, joint, law), g in sorted(groups.items()):
        delays = [r["delay"] for r in g if r["detected"] and not r["false_alarm"] and r["delay"] is not None]
        p = _percentiles(delays)
        lines.append(f"| {kind} | {joint} | {law} | {len(g)} | {_pct(sum(r['detected'] for r in g), len(g))} | "
                     f"{_pct(sum(r['correct'] for r in g), len(g))} | {_pct(sum(r['false_alarm'] for r in g), len(g))} | "
                     f"{p[0]} / {p[1]} / {p[2]} |")
    lines += ["", f"## Per fault size (|size| as a multiple of the paper's fault), every {who}", "",
              f"| kind | joint | size × paper | {who} | runs | detected | correctly isolated |", "|---|---|---|---|---|---|---|"]
    groups = defaultdict(list)
    for r in faulty:
        groups[(r["kind"], r["joint"], size_bin(r["size_rel"]), r["diagnoser"])].append(r)
    for (kind, joint, b, law), g in sorted(groups.items()):
        lines.append(f"| {kind} | {joint} | {_bin_label(b)} | {law} | {len(g)} | {_pct(sum(r['detected'] for r in g), len(g))} | "
                     f"{_pct(sum(r['correct'] for r in g), len(g))} |")
    lines += ["", "## Fault-free runs", "",
              f"| {who} | set | model error | noise std × | runs | false alarm (residual raised) | fault latched |",
              "|---|---|---|---|---|---|---|"]
    for law in diagnosers(ok):
        groups = defaultdict(list)
        for r in free:
            if r["diagnoser"] == law:
                groups[(r["set"], r["model_error"], r["noise_scale"])].append(r)
        groups[("all", math.inf, math.inf)] = [r for r in free if r["diagnoser"] == law]
        for (name, me, ns), g in sorted(groups.items(), key=lambda kv: (kv[0][0] == "all",) + kv[0]):
            if not g:
                continue
            cells = ("all", "", "") if name == "all" else (name, _model_error(g[0]), f"{ns:g}")
            lines.append(f"| {law} | {' | '.join(cells)} | {len(g)} | {_pct(sum(r['false_alarm'] for r in g), len(g))} | "
                         f"{_pct(sum(r['detected'] for r in g), len(g))} |")
    lines += ["", "## Delays t_fault − onset by profile [ms] (runs without an alarm before the onset)", "",
              f"| kind | profile | {who} | detected | p50 / p90 / p99 | correctly isolated | p50 / p90 / p99 |",
              "|---|---|---|---|---|---|---|"]
    for kind in ("actuator", "sensor"):
        for profile in ("step", "ramp", "intermittent"):
            for law in diagnosers(ok):
                g = [r for r in faulty if r["kind"] == kind and r["profile"] == profile and r["diagnoser"] == law
                     and r["detected"] and not r["false_alarm"] and r["delay"] is not None]
                if g:
                    c = [r["delay"] for r in g if r["correct"]]
                    lines.append(f"| {kind} | {profile} | {law} | {len(g)} | {' / '.join(_percentiles([r['delay'] for r in g]))} | "
                                 f"{len(c)} | {' / '.join(_percentiles(c))} |")
    confusion = defaultdict(int)
    for r in faulty:
        if not r["correct"]:
            confusion[(r["code"], r["fault"], r["false_alarm"])] += 1
    if confusion:
        lines += ["", "## Faulty runs not correctly isolated", "", "| injected code | isolated as | alarm before onset | runs |",
                  "|---|---|---|---|"]
        for (c, f, fa), n in sorted(confusion.items()):
            lines.append(f"| {c} | {f} | {'yes' if fa else 'no'} | {n} |")
    ks, curves = operating_curve(ok)
    if curves:
        lines += ["", "## Threshold sweep (operating curve; approximations in campaign/report.py)", "",
                  "| k | " + " | ".join(f"{law} false alarm / residual after onset" for law in curves) + " |",
                  "|---|" + "---|" * len(curves)]
        for i, k in enumerate(ks):
            if i % 4 == 0:  # k = 0.25 x 2^(n/2)
                cells = [f"{100 * fa[i]:.0f} % / {100 * det[i]:.0f} %" for fa, det in curves.values()]
                lines.append(f"| {k:g} | " + " | ".join(cells) + " |")
    if err:
        lines += ["", "## Runs with status error", ""]
        lines += [f"- `{r['run_id']}` ({r['kind']} {r['joint'] or ''} {r['diagnoser']}): {r['error']}" for r in sorted(err, key=lambda r: r["run_id"])]
    return "\n".join(lines) + "\n"


#: Plot colour of each diagnoser.
COLOURS = {"super_twisting": "tab:blue", "suboptimal": "tab:orange", diagnoser(2, "super_twisting"): "tab:red",
           diagnoser(2, "suboptimal"): "tab:green"}


def plots(recs: list[dict], out: str, thresholds: dict | None = None) -> list[str]:
    """detection_rate.png, delay.png, operating_curve.png in `out`; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in recs if r["status"] == "ok"]
    faulty = [r for r in ok if r["kind"] != "none"]
    colours = COLOURS
    paths = []
    # Detection and correct isolation against |size|, per kind (rows) and joint (columns).
    fig, axes = plt.subplots(2, 3, figsize=(13, 7), constrained_layout=True)
    for row, kind in enumerate(("actuator", "sensor")):
        for col, joint in enumerate((1, 2, 3)):
            ax = axes[row, col]
            for law in diagnosers(ok):
                g = [r for r in faulty if r["kind"] == kind and r["joint"] == joint and r["diagnoser"] == law and r["profile"] == "step"]
                bins = defaultdict(list)
                # A sweep's grid sizes as they are; drawn sizes binned by PLOT_EDGES.
                grid = len({size_label(r["size_rel"]) for r in g}) <= 16
                for r in g:
                    bins[size_label(r["size_rel"]) if grid else int(np.searchsorted(PLOT_EDGES, abs(r["size_rel"])))].append(r)
                if not bins:
                    continue
                keys = sorted(bins)
                x = [np.mean([abs(r["size"]) for r in bins[b]]) for b in keys]
                ax.plot(x, [np.mean([r["detected"] for r in bins[b]]) for b in keys], "o-", color=colours[law], label=f"{law} detected")
                ax.plot(x, [np.mean([r["correct"] for r in bins[b]]) for b in keys], "s--", color=colours[law], label=f"{law} correct isolation")
            if kind == "actuator" and thresholds:
                ax.axvline(thresholds["T_tau"][joint - 1], color="grey", lw=0.8, ls=":", label="T_tau")
            ax.set_title(f"{kind} {joint}")
            ax.set_xscale("log")  # size sweeps span 0.02-1.5 x the paper's fault
            ax.set_xlabel("|fault| [N.m]" if kind == "actuator" else "|fault| [deg]")
            ax.set_ylim(-0.05, 1.05)
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("rate")
    axes[1, 0].set_ylabel("rate")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=5, bbox_to_anchor=(0.5, -0.06))
    fig.suptitle("Step faults: detection and correct-isolation rate against fault size (binned)")
    paths.append(os.path.join(out, "detection_rate.png"))
    fig.savefig(paths[-1], dpi=110, bbox_inches="tight")
    plt.close(fig)
    # Delay distribution (empirical CDF) per kind and law.
    fig, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    for kind, ls in (("actuator", "-"), ("sensor", "--")):
        for law in diagnosers(ok):
            d = np.sort([r["delay"] * 1e3 for r in faulty if r["kind"] == kind and r["diagnoser"] == law and r["detected"]
                         and not r["false_alarm"] and r["delay"] is not None])
            if d.size:
                ax.step(np.maximum(d, 1.0), np.arange(1, d.size + 1) / d.size, where="post", ls=ls, color=colours[law],
                        label=f"{kind}, {law} ({d.size})")
    ax.set_xscale("log")
    ax.set_xlabel("detection delay t_fault − onset [ms] (all profiles and sizes)")
    ax.set_ylabel("fraction of detected runs")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title("Detection delay distribution")
    paths.append(os.path.join(out, "delay.png"))
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    # Operating curve, and both rates against k.
    ks, curves = operating_curve(ok)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5), constrained_layout=True)
    i1 = int(np.argmin(np.abs(ks - 1.0)))
    for law, (fa, det) in curves.items():
        ax.plot(fa, det, ".-", color=colours[law], label=law)
        ax.plot(fa[i1], det[i1], "*", color=colours[law], ms=14, mec="k", label=f"{law}, k = 1")
        bx.plot(ks, det, "-", color=colours[law], label=f"{law}: faulty runs, residual after onset")
        bx.plot(ks, fa, "--", color=colours[law], label=f"{law}: fault-free runs, residual raised")
    ax.set_xlabel("false-alarm rate (fault-free runs with a residual raised)")
    ax.set_ylabel("faulty runs with a residual raised after onset")
    ax.set_xlim(-0.02, 1.02)
    ax.set_ylim(-0.02, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    ax.set_title(f"Operating curve: thresholds k T, k = {ks[0]:g} … {ks[-1]:g}")
    bx.set_xscale("log")
    bx.set_xticks([0.25, 0.5, 1, 2, 4, 8], ["0.25", "0.5", "1", "2", "4", "8"])
    bx.minorticks_off()
    bx.axvline(1.0, color="grey", lw=0.8, ls=":")
    bx.set_xlabel("threshold scale k")
    bx.set_ylabel("rate")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=8)
    bx.set_title("Rates against k (latch not re-run, see report.py)")
    paths.append(os.path.join(out, "operating_curve.png"))
    fig.savefig(paths[-1], dpi=110)
    plt.close(fig)
    return paths
