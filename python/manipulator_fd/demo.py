"""The main job: the fault-free case and the paper's six experiments, with both laws, through the
coupled FMUs (`run_scenarios`); the detection table and the FS/FT tables (`report`), the plots
(`write_plots`).

Its command line is ``manipulator-fd demo`` (``manipulator-fd demo --help`` lists the options;
``python -m manipulator_fd.demo`` is the same).
"""

from __future__ import annotations

import os

from . import plots
from .master import simulate
from .metrics import evaluate, fs_ft_table
from .scenarios import LAWS, PAPER, fault_free


def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def run_scenarios(plant: str, fd: str) -> tuple[list, dict]:
    """The fault-free case and the paper's six experiments with both laws through the coupled
    FMUs: (the outcomes in run order, {(law, scenario name): (scenario, run)})."""
    outcomes, runs = [], {}
    scenarios = [fault_free()] + PAPER
    for law, code in LAWS.items():
        for sc in scenarios:
            run = simulate(plant, fd, sc.t_end, plant_params=sc.plant, fd_params={"law": code})
            t_settle = 1.0
            runs[(law, sc.name)] = (sc, run)
            outcomes.append(evaluate(run, sc, law, t_settle))
    return outcomes, runs


def report(outcomes: list, runs: dict) -> str:
    """The detection table of `run_scenarios`' outcomes, the count isolated correctly, and the
    FS/FT tables (Tables III-V), as the command prints them."""
    lines = []
    head = f"{'scenario':<22} {'law':<15} {'injected':>8} {'isolated':>8} {'detected at [s]':>15} {'delay [ms]':>10} {'code [ms]':>9} {'false alarm':>11} {'dtau err':>8} {'FS [N.m]':>8}"
    lines.append(head)
    lines.append("-" * len(head))
    for o in outcomes:
        delay = None if o.delay is None else o.delay * 1e3
        # When the fault code appeared, after the onset (t_fault is the first flag, earlier).
        coded = None if o.isolated_at is None or o.delay is None else (o.isolated_at - o.scenario.t_fault) * 1e3
        err = None if o.dtau_error is None else 100 * o.dtau_error
        lines.append(f"{o.scenario.name:<22} {o.law:<15} {o.scenario.code:>8} {o.fault:>8} {fmt(o.detected_at, '15.3f')} "
                     f"{fmt(delay, '10.0f')} {fmt(coded, '9.0f')} {('yes' if o.false_alarm else 'no'):>11} {fmt(err, '7.1f') + ('%' if err is not None else ''):>8} {fmt(o.fs, '8.1f')}")
    ok = sum(o.correct for o in outcomes)
    lines.append(f"\n{ok} of {len(outcomes)} runs isolated correctly with no false alarm\n")
    # Table III layout.
    lines.append("FS of the actuator FD, (22) [N.m] (Table III)")
    lines.append(f"{'signal':<22} {'Sub-Optimal':>14} {'Super-Twisting':>16}")
    for j in (1, 2, 3):
        cells = []
        for law in ("suboptimal", "super_twisting"):
            o = next(o for o in outcomes if o.law == law and o.scenario.kind == "actuator" and o.scenario.joint == j)
            cells.append(f"{o.fs:.1f}")
        lines.append(f"{'FS(dtau_hat_%d)' % j:<22} {cells[0]:>14} {cells[1]:>16}")
    for law in ("suboptimal", "super_twisting"):
        lines.append(f"\nFS/FT of the sensor FD, (23)-(24) [rad/s2], {law} (Tables IV/V)")
        for sc in PAPER[3:]:
            _, run = runs[(law, sc.name)]
            lines.append(f"  {sc.name}")
            lines.append(f"  {'':<14}" + "".join(f"{'Obs. (%d)' % i:>22}" for i in (1, 2, 3)))
            for j, row in zip((1, 2, 3), fs_ft_table(run, sc, 1.0)):
                lines.append(f"  {'FS(rho_%d^(i))' % j:<14}" + "".join(f"{c:>22}" for c in row))
    return "\n".join(lines)


def write_plots(runs: dict, out: str) -> None:
    """The figures of `run_scenarios`' runs into the folder `out` (which exists): per law, the
    actuator FD's, the GOS's of each sensor experiment and the flags of every scenario."""
    scenarios = [fault_free()] + PAPER
    for law in LAWS:
        act = {sc.joint: runs[(law, sc.name)] for sc in PAPER[:3]}
        plots.actuator_figure(act, law, os.path.join(out, f"actuator_fd_{law}.png"))
        for sc in PAPER[3:]:
            plots.gos_figure(sc, runs[(law, sc.name)][1], law, os.path.join(out, f"gos_{plots.slug(sc.name)}_{law}.png"))
        for sc in scenarios:
            plots.flags_figure(sc, runs[(law, sc.name)][1], law, os.path.join(out, f"flags_{plots.slug(sc.name)}_{law}.png"))


if __name__ == "__main__":
    import sys

    from manipulator_fd.cli import main
    raise SystemExit(main(["demo", *sys.argv[1:]]))
