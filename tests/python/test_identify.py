"""Identification (python/manipulator_fd/identify.py): the regressor against the independent
Lagrangian model, the base parameters of a drawn +-20 % plant recovered from 60 s of
trajectory = 2, the physical set with the plant's B, n, g, and the errors on bad logs."""

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.util import write_csv

from manipulator_fd import identify as idf
from reference_arm import ReferenceArm

ROOT = Path(__file__).resolve().parents[2]


def true_values(plant_params):
    return {**idf.nominal_model(), **plant_params}


def tau_of(arm, q, qd, qdd):
    return arm.inertia(q) @ qdd + arm.coriolis(q, qd) + arm.gravity(q) + arm.friction(qd)


@pytest.mark.timeout(120)
def test_the_regressor_times_the_base_parameters_is_the_lagrangian_model():
    rng = np.random.default_rng(3)
    for _ in range(3):
        values = {**idf.nominal_model()}
        for name in ("l", "lc", "m", "I", "Jm", "kr", "Fv", "Fc"):
            for i in (1, 2, 3):
                values[f"{name}[{i}]"] *= rng.uniform(0.5, 1.5)
        arm = ReferenceArm(values)
        beta = idf.base_parameters(values)
        q, qd, qdd = (rng.uniform(-2, 2, (20, 3)) for _ in range(3))
        Y = idf.regressor(q, qd, qdd, idf.vec(values, "l"), values["g"], values["coulomb_velocity"])
        for k in range(20):
            expected = tau_of(arm, q[k], qd[k], qdd[k])
            assert np.allclose(Y[k] @ beta, expected, rtol=1e-12, atol=1e-10)


@pytest.mark.timeout(120)
def test_exactly_14_combinations_of_the_physical_parameters_are_identifiable():
    """The Jacobian of the Lagrangian model's torques over many samples with respect to the 18
    unknown physical parameters (m, lc, I, Jm, Fv, Fc) has rank 14, the number of base parameters;
    K1 and r1 = kr1^2 Jm1 enter only as their sum (dtau/dJm1 = kr1^2 dtau/dI1)."""
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-2, 2, (40, 3)) for _ in range(3))
    names = [f"{n}[{i}]" for n in ("m", "lc", "I", "Jm", "Fv", "Fc") for i in (1, 2, 3)]
    base = dict(idf.nominal_model())

    def torques(values):
        arm = ReferenceArm(values)
        return np.concatenate([tau_of(arm, q[k], qd[k], qdd[k]) for k in range(len(q))])

    J = np.empty((3 * len(q), len(names)))
    for c, name in enumerate(names):
        # τ is at most quadratic in each parameter (m lc², m l lc): central differences are exact
        # but for rounding, smaller with a larger step.
        step = 1e-3 * base[name]
        hi, lo = dict(base), dict(base)
        hi[name] += step
        lo[name] -= step
        J[:, c] = (torques(hi) - torques(lo)) / (2 * step)
    s = np.linalg.svd(J / np.linalg.norm(J, axis=0), compute_uv=False)
    assert s[13] / s[0] > 1e-4 and s[14] / s[0] < 1e-8, s / s[0]
    kr1 = base["kr[1]"]
    assert np.allclose(J[:, names.index("Jm[1]")], kr1**2 * J[:, names.index("I[1]")], rtol=1e-6, atol=1e-6)
    # The model's own regressor has full column rank on the same samples.
    Y = idf.regressor(q, qd, qdd, idf.vec(base, "l"), base["g"], base["coulomb_velocity"]).reshape(-1, 14)
    assert np.linalg.matrix_rank(Y / np.linalg.norm(Y, axis=0)) == 14


@pytest.fixture(scope="module")
def identified(excitation_log):
    return idf.identify(idf.read_log(excitation_log))


@pytest.mark.timeout(120)
def test_identification_recovers_the_base_parameters_of_a_drawn_plant(identified, drawn_plant):
    truth = idf.base_parameters(true_values(drawn_plant))
    err = np.abs(identified.base - truth)
    tol = np.maximum(0.02 * np.abs(truth), 3 * identified.std)
    assert np.all(err <= tol), {n: f"{e / abs(t):.2%}" for n, e, t in zip(idf.BASE, err, truth)}
    # Much better than the 2 % asked: every one within 0.5 %.
    assert np.all(err <= 0.005 * np.abs(truth))
    assert identified.cond < 10
    assert np.all(identified.rms < [1.0, 0.5, 0.05])


@pytest.mark.timeout(120)
def test_the_physical_set_has_the_plants_dynamics(identified, drawn_plant, fd_fmu, excitation_log):
    fd = identified.fd_params
    md = {v.name: v for v in read_model_description(fd_fmu).modelVariables}
    for name, value in fd.items():
        v = md[name]
        assert v.causality == "parameter" and float(v.min) <= value <= float(v.max), name
    for i in (1, 2, 3):
        assert 0 < fd[f"lc[{i}]"] <= fd[f"l[{i}]"] and fd[f"I[{i}]"] > 0
    # Same base parameters, hence the same B, C q̇, g and friction as the true plant.
    assert np.allclose(idf.base_parameters(fd), identified.base, rtol=1e-12)
    true_arm, arm = ReferenceArm(true_values(drawn_plant)), ReferenceArm(fd)
    log = idf.read_log(excitation_log)
    for k in range(2000, len(log.t), 2500):
        q = log.q_meas[k]
        qd = np.array([0.7, -1.1, 1.9]) * math.sin(k)
        B, B0 = arm.inertia(q), true_arm.inertia(q)
        assert np.abs(B - B0).max() <= 2e-3 * np.abs(B0).max()
        g, g0 = arm.gravity(q), true_arm.gravity(q)
        assert np.abs(g - g0).max() <= 2e-3 * np.abs(g0).max()
        n, n0 = arm.coriolis(q, qd) + arm.friction(qd), true_arm.coriolis(q, qd) + true_arm.friction(qd)
        assert np.abs(n - n0).max() <= 2e-3 * np.abs(n0).max()


def test_the_data_sheet_is_read_from_the_fds_start_values(fd_fmu, tmp_path):
    md = {v.name: v for v in read_model_description(fd_fmu).modelVariables}
    sheet = idf.nominal_model(fd_fmu)
    assert set(sheet) == set(idf.MODEL_NAMES)
    assert all(float(md[name].start) == value for name, value in sheet.items())
    missing = str(tmp_path / "none.fmu")
    with pytest.raises(idf.IdentificationError, match="none.fmu: cannot read the FD's nominal model"):
        idf.nominal_model(missing)


def test_a_first_moment_beyond_the_data_sheet_mass_takes_a_heavier_link():
    """Link 3 with m3 lc3 = 0.72 kg.m and K3 = 0.0998 kg.m2: the data sheet's 5 kg would need
    lc3 = 0.144 m and I3 = 0.0998 - 0.72^2/5 < 0, so the mass grows until I3 = 1 % of K3."""
    beta = idf.base_parameters(idf.nominal_model())
    beta[7], beta[2] = 0.72, 0.0998
    notes = []
    fd = idf.physical_set(beta, np.zeros(14), idf.nominal_model(), notes)
    assert fd["m[3]"] == pytest.approx(0.72**2 / (0.99 * 0.0998))
    assert fd["I[3]"] == pytest.approx(0.01 * 0.0998)
    assert fd["m[3]"] * fd["lc[3]"] == pytest.approx(0.72)
    assert any("m[3]" in n for n in notes)
    assert np.allclose(idf.base_parameters(fd), beta)


def test_a_rotor_lighter_than_the_data_sheets_gives_its_share_to_link_1():
    """drawn_plant(17): Jm1 x 0.8 and a light link 1, so the data sheet's Jm1 would leave
    K1 = I1 + m1 lc1^2 < 0; K1 + kr1^2 Jm1 is one base parameter, so r1 takes what link 1 cannot
    hold, with the same base parameters (the same B(q))."""
    beta = idf.base_parameters({**idf.nominal_model(), **idf.drawn_plant(17)})
    notes = []
    fd = idf.physical_set(beta, np.zeros(14), idf.nominal_model(), notes)
    assert fd["I[1]"] > 0 and 0 < fd["lc[1]"] <= fd["l[1]"] and fd["Jm[1]"] > 0
    assert fd["Jm[1]"] < idf.nominal_model()["Jm[1]"]
    assert any("Jm[1]" in n for n in notes)
    assert np.allclose(idf.base_parameters(fd), beta, rtol=1e-12)


def test_no_consistent_set_is_an_error_naming_the_link():
    beta = idf.base_parameters(idf.nominal_model())
    beta[6] = 0.5  # s2 < m3 l2: link 2 would need a negative first moment
    with pytest.raises(idf.IdentificationError, match="first moment m2 lc2"):
        idf.physical_set(beta, np.zeros(14), idf.nominal_model())
    beta = idf.base_parameters(idf.nominal_model())
    beta[8] = -3.0  # Fv1 negative beyond its standard deviation
    with pytest.raises(idf.IdentificationError, match="Fv1 = -3 .* is negative"):
        idf.physical_set(beta, np.full(14, 0.1), idf.nominal_model())


# -- bad logs -------------------------------------------------------------------------------------


def rewrite(src, dst, rows=None, drop=None, edit=None, every=1):
    """Copy the CSV `src` to `dst`: every `every`-th of the first `rows` data rows, without column
    `drop`, with `edit(k, row, header)` applied to data row k."""
    with open(src, newline="") as f:
        lines = list(csv.reader(f))
    header, data = lines[0], lines[1:]
    data = data[:rows:every]
    if edit:
        data = [edit(k, list(r), header) for k, r in enumerate(data)]
    if drop:
        j = header.index(drop)
        header = header[:j] + header[j + 1:]
        data = [r[:j] + r[j + 1:] for r in data]
    with open(dst, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(data)
    return str(dst)


def nan_at(k0, column):
    def edit(k, row, header):
        if k == k0:
            row[header.index(column)] = "nan"
        return row

    return edit


@pytest.mark.timeout(120)
@pytest.mark.parametrize("case, match", [
    ("missing", r"missing column\(s\) q_meas\[2\]"),
    ("nan", r"non-finite value nan in column tau\[1\] at t = 30 s"),
    ("short", r"too short, 8\.999 s"),
    ("2 ms", r"not uniform 1 kHz: time step 0\.002 s"),
])
def test_a_bad_log_is_an_error_naming_the_problem(excitation_log, tmp_path, case, match):
    bad = tmp_path / "bad.csv"
    if case == "missing":
        rewrite(excitation_log, bad, drop="q_meas[2]")
    elif case == "nan":
        rewrite(excitation_log, bad, edit=nan_at(30000, "tau[1]"))
    elif case == "short":
        rewrite(excitation_log, bad, rows=9000)
    else:
        rewrite(excitation_log, bad, every=2)
    with pytest.raises(idf.IdentificationError, match=match):
        idf.identify(idf.read_log(str(bad)))


@pytest.mark.timeout(120)
def test_a_log_at_rest_is_not_exciting(plant_fmu, drawn_plant, tmp_path):
    r = simulate_fmu(plant_fmu, stop_time=20, step_size=1e-3, output_interval=1e-3,
                     start_values={**drawn_plant, "q_amp[1]": 0, "q_amp[2]": 0, "q_amp[3]": 0},
                     output=idf.COLUMNS[1:])
    write_csv(tmp_path / "rest.csv", r)
    with pytest.raises(idf.IdentificationError, match=r"does not excite the base parameters: condition number"):
        idf.identify(idf.read_log(str(tmp_path / "rest.csv")))


@pytest.mark.timeout(120)
def test_the_command_writes_fd_start_values_and_the_report(excitation_log, tmp_path, identified):
    out, report = tmp_path / "fd_params.json", tmp_path / "report"
    cmd = [sys.executable, "-m", "manipulator_fd.identify", excitation_log, "--out", str(out), "--report", str(report)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=100, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "python")})
    assert p.returncode == 0, p.stderr
    assert "condition number" in p.stdout and "RMS fit error per joint" in p.stdout
    assert json.loads(out.read_text()) == pytest.approx(identified.fd_params, rel=1e-12)
    assert (report / "torque_fit.png").stat().st_size > 10_000
    assert "K1+r1" in (report / "identification.txt").read_text()
    bad = rewrite(excitation_log, tmp_path / "bad.csv", drop="tau[3]")
    p = subprocess.run(cmd[:3] + [bad], capture_output=True, text=True, timeout=100, cwd=ROOT,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "python")})
    assert p.returncode == 2 and "missing column(s) tau[3]" in p.stderr
