"""The flags figure of the demo (python/manipulator_fd/plots.py) read through matplotlib's objects:
one labelled row per flag shaded where the flag is raised, the fault code by name, the onset and
the latch marked."""

import numpy as np
import pytest

from manipulator_fd import plots
from manipulator_fd.master import simulate
from manipulator_fd.scenarios import actuator

FLAGS = ["r_tau[1]", "r_tau[2]", "r_tau[3]", "r_q[1]", "r_q[2]", "r_q[3]"]


def test_fault_codes_by_name():
    # The codes of crates/fd/src/isolation.rs for 3 joints.
    names = {0: "none", 1: "actuator 1", 3: "actuator 3", 4: "sensor 1", 6: "sensor 3",
             7: "several actuators", -1: "unknown"}
    assert {c: plots.fault_name(c) for c in names} == names


@pytest.mark.timeout(60)
def test_a_flags_figure_has_one_labelled_row_per_flag(plant_fmu, fd_fmu, tmp_path):
    sc = actuator(1, -50.0, t_fault=1.5, t_end=2.5)
    run = simulate(plant_fmu, fd_fmu, sc.t_end, plant_params=sc.plant, fd_params={"law": 2})
    latched_at = run.t[np.argmax(run["fault"] != 0)]
    assert run["fault"][-1] == 1 and latched_at > sc.t_fault, "the run must latch actuator 1 after the onset"
    path = tmp_path / "flags.png"
    fig = plots.flags_figure(sc, run, "suboptimal", str(path))
    assert path.stat().st_size > 10_000
    flags_ax, fault_ax = fig.axes

    # One row per flag, r_tau[1] at the top, each shaded exactly while its flag is raised.
    ticks = sorted(zip(flags_ax.get_yticks(), (t.get_text() for t in flags_ax.get_yticklabels())), reverse=True)
    assert [name for _, name in ticks] == FLAGS
    h = run.t[1] - run.t[0]
    for y, name in ticks:
        (bars,) = [c for c in flags_ax.collections if c.get_label() == name]
        boxes = [p.get_extents() for p in bars.get_paths()]
        assert all(y - 0.5 < b.y0 < b.y1 < y + 0.5 for b in boxes), name
        raised = sum(b.x1 - b.x0 for b in boxes)
        assert raised == pytest.approx(run[name][:-1].sum() * h, abs=1e-9), name
    assert any(run["r_tau[1]"]) and not any(run["r_tau[2]"]), "the test needs a raised and a quiet row"

    # The fault row names the codes; the onset and the latch are labelled lines.
    assert [t.get_text() for t in fault_ax.texts if t.get_visible()] == ["none", "actuator 1"]
    lines = {line.get_label(): line.get_xdata()[0] for line in flags_ax.lines if not line.get_label().startswith("_")}
    assert lines == {"fault onset": sc.t_fault, "latched": latched_at}
    assert {t.get_text() for t in flags_ax.texts} >= {"fault onset 1.50 s", f"latched {latched_at:.2f} s"}
