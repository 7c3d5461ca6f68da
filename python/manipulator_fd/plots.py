"""Figures like Figs. 4-7 of the paper, written as PNG."""

from __future__ import annotations

import math
import os

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .master import Run  # noqa: E402
from .scenarios import Scenario  # noqa: E402

LAW_TITLE = {"super_twisting": "super-twisting", "suboptimal": "suboptimal"}


def actuator_figure(runs: dict[int, tuple[Scenario, Run]], law: str, path: str):
    """Figs. 4/5: Δτ and Δτ̂ of each joint in the experiment with the fault on that joint."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for ax, j in zip(axes, (1, 2, 3)):
        sc, run = runs[j]
        ax.plot(run.t, run[f"dtau_applied[{j}]"], "k--", lw=1.2, label=r"$\Delta\tau_%d$" % j)
        ax.plot(run.t, run[f"dtau_hat[{j}]"], "C0", lw=1.0, label=r"$\widehat{\Delta\tau}_%d$" % j)
        ax.set_ylabel(f"joint {j} [N m]")
        ax.legend(loc="lower left")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"Actuator FD ({LAW_TITLE[law]}): $\\Delta\\tau$ and $\\widehat{{\\Delta\\tau}}$")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def gos_figure(scenario: Scenario, run: Run, law: str, path: str):
    """Figs. 6/7: the two non-zero components of the input laws of the three GOS observers."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for ax, i in zip(axes, (1, 2, 3)):
        for j in (1, 2, 3):
            if j != i:
                ax.plot(run.t, run[f"rho[{i},{j}]"], lw=1.0, label=r"$\rho^{(%d)}_%d$" % (i, j))
        ax.set_ylabel(f"observer {i} [rad/s$^2$]")
        ax.legend(loc="upper left")
        ax.grid(alpha=0.3)
        ax.axvline(scenario.t_fault, color="k", ls=":", lw=0.8)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{scenario.name}: filtered GOS injections ({LAW_TITLE[law]})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


#: The joints of the arm the FMUs model.
JOINTS = (1, 2, 3)

#: Row colours of the flags view: the actuator residuals (13) and the sensor residuals (Table I).
FLAG_COLOR = {"r_tau": "C0", "r_q": "C1"}
#: Segment colours of the `fault` row by the kind of fault named.
FAULT_COLOR = {"none": "0.92", "actuator": "#9ecae1", "sensor": "#fdd0a2", "several": "#c7b9e0", "unknown": "#f4a6a6"}


def fault_name(code: int, n: int = len(JOINTS)) -> str:
    """The name of an FD fault code (crates/fd/src/isolation.rs): 0 none, i actuator i, n + i sensor i,
    2n + 1 several actuators, -1 unknown."""
    if code == 0:
        return "none"
    if 1 <= code <= n:
        return f"actuator {code}"
    if n < code <= 2 * n:
        return f"sensor {code - n}"
    if code == 2 * n + 1:
        return "several actuators"
    if code == -1:
        return "unknown"
    return f"code {code}"


def segments(t: np.ndarray, v: np.ndarray) -> list[tuple[float, float, int]]:
    """(start, end, value) of each run of equal samples of `v`, each sample held until the next
    one (the FD's outputs are constant over a communication step)."""
    change = np.flatnonzero(np.diff(v)) + 1
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [len(v) - 1]))
    return [(float(t[a]), float(t[b]), v[a].item()) for a, b in zip(starts, ends)]


def flags_figure(scenario: Scenario, run: Run, law: str, path: str):
    """A logic-analyser view of the diagnosis: one row per residual flag r_tau[j], r_q[j], shaded
    while raised, and the `fault` output by name, with the fault onset and each change of the
    latched fault marked. Returns the figure (closed) for inspection."""
    flags = [f"{kind}[{j}]" for kind in ("r_tau", "r_q") for j in JOINTS]
    fig, (ax, bus) = plt.subplots(2, 1, figsize=(8, 4.6), sharex=True,
                                  gridspec_kw={"height_ratios": [len(flags), 1.3]})
    # Row k from the top: r_tau[1] first.
    rows = {name: len(flags) - 1 - k for k, name in enumerate(flags)}
    for name, y in rows.items():
        on = [(a, b - a) for a, b, v in segments(run.t, run[name].astype(bool)) if v]
        color = FLAG_COLOR[name.split("[")[0]]
        # A light lane for the row, the flag's colour where it is raised.
        ax.axhspan(y - 0.35, y + 0.35, color="0.95", lw=0, zorder=0)
        ax.broken_barh(on, (y - 0.35, 0.7), facecolor=color, edgecolor=color, lw=0.8, label=name)
    ax.axhline(len(JOINTS) - 0.5, color="0.4", lw=0.8)
    for y, group in ((len(JOINTS) * 1.5 - 0.5, "actuator (13)"), (len(JOINTS) / 2 - 0.5, "sensor (Table I)")):
        ax.text(1.01, y, group, transform=ax.get_yaxis_transform(), rotation=-90, ha="left", va="center",
                fontsize=8, color="0.3")
    ax.set_yticks(list(rows.values()), list(rows))
    ax.set_ylim(-0.6, len(flags) - 0.4)
    ax.tick_params(axis="y", length=0)
    ax.set_title(f"{scenario.name}: residual flags and isolated fault ({LAW_TITLE[law]})", pad=22)
    ax.grid(axis="x", alpha=0.3)

    fault = run["fault"].astype(int)
    names = []
    for a, b, code in segments(run.t, fault):
        name = fault_name(code)
        bus.broken_barh([(a, b - a)], (0.1, 0.8), facecolor=FAULT_COLOR[name.split()[0]], edgecolor="0.3", lw=0.8)
        names.append((a, b, bus.text((a + b) / 2, 0.5, name, ha="center", va="center", fontsize=9)))
    bus.set_ylim(0, 1)
    bus.set_yticks([0.5], ["fault"])
    bus.tick_params(axis="y", length=0)
    bus.set_xlim(run.t[0], run.t[-1])
    bus.set_xlabel("t [s]")

    # Vertical lines through both rows, labelled above the flags.
    marks = []
    if run.t[0] <= scenario.t_fault <= run.t[-1]:
        marks.append((scenario.t_fault, "fault onset", "C3", ":"))
    latched = False
    for a, _, code in segments(run.t, fault)[1:]:
        marks.append((a, "cleared" if code == 0 else "replaced" if latched else "latched", "k", "--"))
        latched = code != 0
    for x, what, color, ls in marks:
        for axis in (ax, bus):
            axis.axvline(x, color=color, ls=ls, lw=1.0, label=what if axis is ax else None)
    fig.tight_layout()

    renderer = fig.canvas.get_renderer()
    edges = ax.get_window_extent(renderer)
    placed = []
    for x, what, color, _ in marks:
        # The onset's label to the left of its line, the others to the right (the latch follows
        # the onset by a few hundred ms), on the other side where the axes end; one line higher
        # while it would cover a label already placed.
        label = ax.annotate(f"{what} {x:.2f} s", (x, 1.0), xycoords=("data", "axes fraction"),
                            xytext=(0, 2), textcoords="offset points", va="bottom", fontsize=8, color=color)
        left = what == "fault onset"
        for _ in range(2):
            label.set_ha("right" if left else "left")
            label.xyann = (-3 if left else 3, 2)
            box = label.get_window_extent(renderer)
            if edges.x0 <= box.x0 and box.x1 <= edges.x1:
                break
            left = not left
        while any(label.get_window_extent(renderer).overlaps(o) for o in placed):
            label.xyann = (label.xyann[0], label.xyann[1] + 10)
        placed.append(label.get_window_extent(renderer))
    # A segment too short for its name keeps only its colour rather than covering its neighbours.
    for a, b, text in names:
        width = bus.transData.transform((b, 0))[0] - bus.transData.transform((a, 0))[0]
        text.set_visible(text.get_window_extent(renderer).width < width - 4)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return fig


def slug(s: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in s).strip("_").replace("__", "_")


def ensure(folder: str) -> str:
    os.makedirs(folder, exist_ok=True)
    return folder
