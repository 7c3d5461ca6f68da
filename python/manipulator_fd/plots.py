"""Figures like Figs. 4-7 of the paper, written as PNG."""

from __future__ import annotations

import os

import matplotlib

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


def flags_figure(scenario: Scenario, run: Run, law: str, path: str):
    """The residual flags r_tau, r_q and the latched fault code."""
    fig, axes = plt.subplots(3, 1, figsize=(8, 5), sharex=True)
    for j in (1, 2, 3):
        axes[0].step(run.t, run[f"r_tau[{j}]"] * 0.9 + 1.1 * (j - 1), where="post", label=f"r_tau[{j}]")
        axes[1].step(run.t, run[f"r_q[{j}]"] * 0.9 + 1.1 * (j - 1), where="post", label=f"r_q[{j}]")
    axes[2].step(run.t, run["fault"], where="post", color="k")
    axes[0].set_ylabel("r_tau")
    axes[1].set_ylabel("r_q")
    axes[2].set_ylabel("fault")
    for ax in axes:
        ax.axvline(scenario.t_fault, color="r", ls=":", lw=0.8)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper left", fontsize=7, ncol=3)
    axes[1].legend(loc="upper left", fontsize=7, ncol=3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"{scenario.name}: residuals and isolated fault ({LAW_TITLE[law]})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def slug(s: str) -> str:
    return "".join(c if c.isalnum() else "_" for c in s).strip("_").replace("__", "_")


def ensure(folder: str) -> str:
    os.makedirs(folder, exist_ok=True)
    return folder
