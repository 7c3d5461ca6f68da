"""Fault-injection campaigns (python/manipulator_fd/campaign): campaigns/small.toml (the paper's
six faults with both laws, fault-free runs with noise and model error) run locally and through a
dask.distributed LocalCluster, resumed, and runs that fail, never end or find no worker."""

import filecmp
import hashlib
import os
import time
from pathlib import Path

import numpy as np
import pytest

from manipulator_fd import campaign
from manipulator_fd.campaign import report, spec, table, task
from manipulator_fd.campaign.task import CRASH_ENV, HANG_ENV
from manipulator_fd.scenarios import LAWS

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "campaigns" / "small.toml"
#: Detection delay bound of tests/python/test_fd.py (the filter (12) alone takes ~150 ms to 63 %).
MAX_DELAY = 0.3


@pytest.fixture(scope="module")
def small(tmp_path_factory, dist, plant_fmu, fd_fmu):
    """campaigns/small.toml run once in a local pool of 2 processes."""
    out = tmp_path_factory.mktemp("small")
    return campaign.run(SMALL, str(out), dist=str(dist), workers=2, progress=False)


def test_expansion_is_deterministic_with_stable_ids():
    a, b = spec.load(SMALL), spec.load(SMALL)
    assert a.scenarios == b.scenarios
    ids = [sc["run_id"] for sc in a.scenarios]
    assert len(ids) == len(set(ids)) == 36
    assert all(spec.run_id({k: v for k, v in sc.items()}) == sc["run_id"] for sc in a.scenarios)
    # The law is crossed, not drawn: each fault-free draw runs with both laws on the same plant.
    free = [sc for sc in a.scenarios if sc["kind"] == "none"]
    by_draw = {}
    for sc in free:
        by_draw.setdefault((sc["noise_seed"], str(sc["factors"])), set()).add(sc["law"])
    assert len(by_draw) == 12 and all(laws == set(LAWS) for laws in by_draw.values())
    assert all(0.95 <= f <= 1.05 for sc in free for fs in sc["factors"].values() for f in fs)


def test_campaign_file_errors():
    with pytest.raises(spec.CampaignError, match="unknown keys"):
        spec.expand({"set": [{"kind": "actuator", "sizes": [1.0]}]})
    with pytest.raises(spec.CampaignError, match="kind"):
        spec.expand({"set": [{"kind": "motor"}]})
    with pytest.raises(spec.CampaignError, match="unknown keys"):
        spec.expand({"campaign": {"sed": 1}, "set": [{}]})
    with pytest.raises(spec.CampaignError, match="no \\[\\[set\\]\\]"):
        spec.expand({"campaign": {"seed": 1}})
    for bad in (0, -5, "60", float("nan")):
        with pytest.raises(spec.CampaignError, match="run_timeout"):
            spec.expand({"campaign": {"run_timeout": bad}, "set": [{}]})
    # The time limit is the campaign's, not a scenario parameter: the same runs and run ids.
    timed = spec.expand({"campaign": {"run_timeout": 60}, "set": [{}]})
    assert timed.run_timeout == 60.0 and timed.scenarios == spec.expand({"set": [{}]}).scenarios


#: Run count and SHA-256 of the space-joined run ids, in file order, of the campaign files written
#: before error_params and commission existed: the same files must give the same runs.
PINNED_IDS = {
    "default.toml": (1192, "79e86af559c29f4b33a7ba8ad26f38a5443017057dc4a0df8eb1a7e866302147"),
    "small.toml": (36, "db925db04678d6772c421f263372b794c8368f7bcbe118f0d519f954bf114d5e"),
}


@pytest.mark.parametrize("name", sorted(PINNED_IDS))
def test_run_ids_of_the_existing_campaign_files_are_unchanged(name):
    ids = [sc["run_id"] for sc in spec.load(ROOT / "campaigns" / name).scenarios]
    assert (len(ids), hashlib.sha256(" ".join(ids).encode()).hexdigest()) == PINNED_IDS[name]


def test_error_params_all_draws_six_parameters_and_changes_the_ids():
    base = {"campaign": {"seed": 4}, "set": [{"law": "suboptimal", "kind": "none", "model_error": 0.2, "runs": 3}]}
    old = spec.expand(base).scenarios
    explicit = spec.expand({**base, "set": [{**base["set"][0], "error_params": "default"}]}).scenarios
    assert explicit == old  # the default written out is the same runs, the same ids
    new = spec.expand({**base, "set": [{**base["set"][0], "error_params": "all"}]}).scenarios
    assert all(list(sc["factors"]) == ["m", "lc", "I", "Jm", "Fv", "Fc"] for sc in new)
    assert all(0.8 <= f <= 1.2 for sc in new for fs in sc["factors"].values() for f in fs)
    assert not {sc["run_id"] for sc in new} & {sc["run_id"] for sc in old}
    with pytest.raises(spec.CampaignError, match="error_params"):
        spec.expand({"set": [{"model_error": 0.1, "error_params": "most"}]})
    with pytest.raises(spec.CampaignError, match="commission"):
        spec.expand({"set": [{"commission": 1}]})


COMPARED = [["uio", "super_twisting"], ["uio", "suboptimal"], ["momentum", "suboptimal"]]


def _draw(sc):
    """What a scenario drew: its plant, noise and fault."""
    return (sc["set"], str(sc["factors"]), sc["noise_seed"], sc["onset"], sc["size"], sc["kind"], sc["joint"])


def test_diagnosers_are_crossed_on_the_same_draws():
    """Every (observer, law) pair of a scenario runs on the same plant, noise, fault and onset; the
    observers take no random number, so the UIO's runs are those of a file without them."""
    doc = {"campaign": {"seed": 5, "model_error": 0.2, "noise_seed": "random", "onset": {"min": 2.5, "max": 5.5},
                        "sign": {"choice": [-1, 1]}},
           "set": [{"kind": "actuator", "joint": [1, 3], "size_rel": [0.2, 0.5], "runs": 2, "diagnosers": COMPARED},
                   {"kind": "none", "runs": 3, "actuator_observer": [1, "momentum"], "law": "suboptimal"}]}
    c = spec.expand(doc).scenarios
    by_draw = {}
    for sc in c:
        by_draw.setdefault(_draw(sc), []).append((sc["actuator_observer"], sc["law"]))
    assert len(c) == 3 * 8 + 2 * 3 == len({sc["run_id"] for sc in c})
    faulty = [v for k, v in by_draw.items() if k[5] == "actuator"]
    assert len(faulty) == 8 and all(v == [(1, "super_twisting"), (1, "suboptimal"), (2, "suboptimal")] for v in faulty)
    free = [v for k, v in by_draw.items() if k[5] == "none"]
    assert len(free) == 3 and all(v == [(1, "suboptimal"), (2, "suboptimal")] for v in free)
    # Without the momentum observer: the same runs, run ids and draws as before it existed.
    uio = {**doc, "set": [{k: v for k, v in doc["set"][0].items() if k != "diagnosers"}]}
    assert [sc for sc in c if sc["set"] == "set1" and sc["actuator_observer"] == 1] == spec.expand(uio).scenarios
    for bad, match in (({"diagnosers": [[3, "suboptimal"]]}, "actuator_observer"),
                       ({"diagnosers": COMPARED, "law": "suboptimal"}, "not both"),
                       ({"diagnosers": [COMPARED[0], COMPARED[0]]}, "twice"),
                       ({"plants": 0}, "plants")):
        with pytest.raises(spec.CampaignError, match=match):
            spec.expand({"set": [bad]})


def test_a_plant_pool_shares_k_plants_between_sets_and_their_commissioning():
    """plants = K: draw n of a set has the model error of plant n mod K, the same plant in every
    set; every scenario of a plant and observer shares one commissioning, whatever its noise seed,
    and the observers of a plant are commissioned on the same log."""
    doc = {"campaign": {"seed": 9, "model_error": 0.2, "error_params": "all", "noise_seed": "random", "plants": 3,
                        "commission": True, "diagnosers": COMPARED},
           "set": [{"kind": "sensor", "joint": [1, 2], "runs": 4}, {"kind": "none", "runs": 5}]}
    c = spec.expand(doc).scenarios
    plants = {}
    for sc in c:
        plants.setdefault(sc["plant_index"], set()).add(str(sc["factors"]))
    assert sorted(plants) == [0, 1, 2] and all(len(f) == 1 for f in plants.values())
    free = [sc for sc in c if sc["kind"] == "none" and sc["actuator_observer"] == 1 and sc["law"] == "suboptimal"]
    assert [sc["plant_index"] for sc in free] == [0, 1, 2, 0, 1]
    assert len({sc["noise_seed"] for sc in free}) == 5  # the noise stays each scenario's own
    keys = {(sc["plant_index"], sc["actuator_observer"]): set() for sc in c}
    for sc in c:
        keys[(sc["plant_index"], sc["actuator_observer"])].add(task.commission_key(sc))
    assert all(len(k) == 1 for k in keys.values()) and len(set.union(*keys.values())) == 6
    for p in range(3):
        (uio,), (momentum,) = keys[(p, 1)], keys[(p, 2)]
        assert task.commission_seed(uio) == task.commission_seed(momentum)
    # commission_laws = "own": one commissioning per plant, observer and law.
    own = spec.expand({**doc, "campaign": {**doc["campaign"], "commission_laws": "own"}}).scenarios
    assert len({task.commission_key(sc) for sc in own}) == 9
    assert len({task.commission_seed(task.commission_key(sc)) for sc in own}) == 3


def test_dtau_rms_of_a_known_signal():
    """dtau_rms over the fault-free window: A/sqrt(2) for a sine over whole periods, |c| for a
    constant; the samples outside the window do not count."""
    from manipulator_fd.master import Run
    from manipulator_fd.metrics import dtau_rms

    t = np.arange(0, 6.0 + 5e-4, 1e-3)
    big = np.where(t > 5.0, 100.0, 1.0)  # a fault after 5 s, not in the window
    run = Run(t=t, signals={"dtau_hat[1]": 2.0 * np.sin(2 * np.pi * 5 * t) * big, "dtau_hat[2]": -0.3 * big,
                            "dtau_hat[3]": np.zeros_like(t)})
    rms = dtau_rms(run, 1.0, 5.0)
    assert rms == pytest.approx([2.0 / np.sqrt(2), 0.3, 0.0], rel=1e-3, abs=1e-12)
    assert dtau_rms(run, 7.0, 8.0) is None


def test_commissioned_campaign(tmp_path, dist, fd_fmu):
    """commission = true on +-20 % plants (all six parameters), 20 s excitation logs: the rows are
    commissioned with thresholds of their own, far below the nominal ones, and the commissioned FD
    isolates an actuator-1 fault of half the paper's size (25 N.m, below the nominal T_tau1) and
    raises nothing fault-free; a log too short for the identification is an error row saying so."""
    common = {"model_error": 0.2, "error_params": "all", "noise_seed": "random",
              "commission": True, "commission_duration": 20.0, "t_end": 5.0}
    doc = {"campaign": {"name": "commissioned", "seed": 11},
           # t_settle past the reference's fade-in (the cosine fade-in before commit 1f420c3 stepped
           # its acceleration at t_ramp = 1 s, which raised the momentum observer's Δτ̂_1 to 1.25 x
           # its commissioned threshold at 1.05 s here).
           "set": [{**common, "name": "fault", "kind": "actuator", "joint": 1, "size_rel": 0.5, "onset": 3.0,
                    "diagnosers": [["uio", "suboptimal"], ["momentum", "suboptimal"]], "fd": {"t_settle": 1.5}},
                   {**common, "law": "suboptimal", "name": "free", "kind": "none"},
                   {**common, "law": "suboptimal", "name": "short", "kind": "none", "commission_duration": 5.0}]}
    c = spec.expand(doc)
    # About 15 s of CPU in all (a 20 s log recorded and replayed twice per plant and observer); the
    # limit only bounds a run on a crowded machine.
    res = campaign.run(c, str(tmp_path), dist=str(dist), workers=2, progress=False, make_plots=False, run_timeout=300)
    recs = {r["set"]: r for r in report.parse(res.rows) if r["actuator_observer"] == 1}
    # The momentum observer on the same plant and fault, commissioned on the same log with
    # thresholds of its own; it isolates the fault too.
    (momentum,) = [r for r in report.parse(res.rows) if r["actuator_observer"] == 2]
    assert momentum["status"] == "ok" and momentum["commissioned"], momentum["error"]
    assert momentum["commission_seed"] == recs["fault"]["commission_seed"]
    assert momentum["T_tau[1]"] != recs["fault"]["T_tau[1]"]
    assert momentum["detected"] and momentum["correct"], momentum["fault"]
    nominal = task.start_values(str(fd_fmu))
    for name in ("fault", "free"):
        r = recs[name]
        assert r["status"] == "ok" and r["commissioned"], r["error"]
        assert r["ident_err"] < 0.02
        for j in (1, 2, 3):
            assert 0 < r[f"T_tau[{j}]"] < 0.6 * nominal[f"T_tau[{j}]"], (j, r[f"T_tau[{j}]"])
    fault = recs["fault"]
    assert nominal["T_tau[1]"] > 25.0 and fault["size"] == -25.0
    assert fault["detected"] and fault["correct"] and not fault["false_alarm"], fault["fault"]
    assert 0 <= fault["delay"] < MAX_DELAY
    assert not recs["free"]["false_alarm"] and not recs["free"]["detected"]
    short = recs["short"]
    assert short["status"] == "error" and short["error"].startswith("IdentificationError: commissioning log: too short")
    assert len(os.listdir(tmp_path / campaign.COMMISSION_DIR)) == 4
    assert "## Commissioning" in Path(res.summary_path).read_text()


def test_default_campaign_expands():
    c = spec.load(ROOT / "campaigns" / "default.toml")
    assert 300 <= len(c.scenarios) <= 2000
    kinds = {sc["kind"] for sc in c.scenarios}
    assert kinds == {"none", "actuator", "sensor"}


def test_small_campaign_rates(small):
    """All paper-size faults detected and isolated as injected within MAX_DELAY, no false alarm
    (before the onset of a fault, or anywhere after t_settle in a fault-free run)."""
    recs = report.parse(small.rows)
    assert len(recs) == 36 and all(r["status"] == "ok" for r in recs), [r["error"] for r in recs]
    faulty = [r for r in recs if r["kind"] != "none"]
    assert len(faulty) == 12 and all(abs(r["size_rel"] - 1.0) < 1e-9 for r in faulty)
    for r in faulty:
        what = f"{r['kind']} {r['joint']} {r['law']}"
        assert not r["false_alarm"], what
        assert r["detected"] and r["correct"] and r["fault"] == r["code"], f"{what}: isolated as {r['fault']}"
        assert 0.0 <= r["delay"] < MAX_DELAY, f"{what}: delay {r['delay']}"
        if r["kind"] == "actuator":
            assert r["dtau_error"] <= 0.10 and r["fs"] > 0, what
    free = [r for r in recs if r["kind"] == "none"]
    assert len(free) == 24
    assert not any(r["false_alarm"] or r["detected"] for r in free)
    text = Path(small.summary_path).read_text()
    assert "| super_twisting | all |  |  | 12 | 0 % (0/12) | 0 % (0/12) |" in text
    assert all(os.path.getsize(p) > 10_000 for p in small.plots)


def test_recorded_maxima_reproduce_the_flags_at_k_1(small):
    """The operating curve's inputs: at threshold scale 1 the recorded maxima say what the FD's
    residual flags said (before the onset, and after it)."""
    for r in report.parse(small.rows):
        assert (r["before_k"] > 1.0) == r["false_alarm"], r["run_id"]
        if r["kind"] != "none":
            assert (r["after_k"] > 1.0) == r["residual_after"], r["run_id"]
            assert r["residual_after"]


def test_dask_cluster_gives_the_identical_table(small, tmp_path, dist):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            res = campaign.run(SMALL, str(tmp_path), dist=str(dist), scheduler=client, progress=False, make_plots=False)
    assert len(res.executed) == 36
    assert filecmp.cmp(small.table_path, res.table_path, shallow=False)


def test_resume_runs_only_the_missing_rows(small, tmp_path, dist):
    path = tmp_path / table.FILENAME
    lines = Path(small.table_path).read_text().splitlines(keepends=True)
    dropped = [lines[i].split(",", 1)[0] for i in (1, 7, 20)]
    kept = [l for i, l in enumerate(lines) if i not in (1, 7, 20)]
    # Shuffled order (as appended by finishing tasks) and a last line cut by a crash.
    body = kept[1:]
    body = body[::2] + body[1::2]
    cut = body.pop()
    dropped.append(cut.split(",", 1)[0])
    path.write_text(kept[0] + "".join(body) + cut[: len(cut) // 2])
    res = campaign.run(SMALL, str(tmp_path), dist=str(dist), workers=1, resume=True, progress=False, make_plots=False)
    assert sorted(res.executed) == sorted(dropped)
    assert filecmp.cmp(small.table_path, res.table_path, shallow=False)
    # A table computed with other FMUs is not resumed.
    (tmp_path / campaign.FMUS_FILE).write_text('{"ManipulatorFD.fmu": "0", "ManipulatorPlant.fmu": "0"}')
    with pytest.raises(spec.CampaignError, match="not the ones"):
        campaign.run(SMALL, str(tmp_path), dist=str(dist), workers=1, resume=True, progress=False, make_plots=False)


@pytest.mark.slow
def test_failed_crashed_and_endless_runs_are_rows(tmp_path, dist, monkeypatch):
    """An out-of-range plant parameter makes the FMU return fmi2Error (an FMICallException in
    FMPy): status error with the FMU's message. A worker process that dies: status error too. A
    run that does not end: status error at the per-run time limit (its process killed). The other
    runs are unaffected, also the one cut short by the kill."""
    doc = {
        "campaign": {"name": "errors", "seed": 1, "t_end": 2.0},
        "set": [
            {"name": "bad", "law": "suboptimal", "kind": "none", "plant": {"noise_std[1]": 5.0}},
            {"name": "good", "law": "suboptimal", "kind": "none", "runs": 4, "noise_seed": "random"},
        ],
    }
    c = spec.expand(doc)
    crash, hang = c.scenarios[2]["run_id"], c.scenarios[3]["run_id"]
    monkeypatch.setenv(CRASH_ENV, crash)
    monkeypatch.setenv(HANG_ENV, hang)
    t0 = time.monotonic()
    res = campaign.run(c, str(tmp_path), dist=str(dist), workers=2, progress=False, make_plots=False, run_timeout=8)
    elapsed = time.monotonic() - t0
    rows = res.rows
    assert len(rows) == 5
    bad = rows[c.scenarios[0]["run_id"]]
    assert bad["status"] == "error"
    # The FMI call that failed and what the FMU said of it (manipulator_fd.fmu.FmuError).
    assert bad["error"].startswith("FmuError: ") and "fmi2SetReal failed" in bad["error"]
    assert "noise_std[1] = 5 is outside its range [0, 0.1]" in bad["error"]
    assert rows[crash]["status"] == "error" and "worker process died" in rows[crash]["error"]
    assert rows[hang]["status"] == "error"
    assert rows[hang]["error"] == ("RunTimeout: still running at the per-run time limit of 8 s (run_timeout); "
                                   "its process was killed")
    others = [rows[sc["run_id"]] for sc in c.scenarios[1:] if sc["run_id"] not in (crash, hang)]
    assert [r["status"] for r in others] == ["ok", "ok"]
    assert elapsed < 120, f"{elapsed:.0f} s: the endless run was not stopped at its limit"
    assert "Runs with status error" in Path(res.summary_path).read_text()
    # The same rows in the written table.
    assert table.read(res.table_path) == rows


@pytest.mark.slow
def test_a_dask_worker_that_dies_is_an_error_row_the_others_run(tmp_path, dist):
    """On a LocalCluster of worker processes, one run kills its worker on every attempt: that run
    is a KilledWorker row, the runs queued beside it (which Dask blames too) are re-run and ok.

    The LocalCluster gives up on a worker that is absent lost-worker-timeout (15 s) after any
    earlier death: on a busy machine the nanny's restarts outlast that and the cluster ends with no
    worker (a row "NoWorker" then, no longer a hang), so the test waits longer; one allowed failure
    instead of 3 halves the restarts."""
    distributed = pytest.importorskip("distributed")
    import dask

    doc = {"campaign": {"name": "killed", "seed": 3, "t_end": 2.0},
           "set": [{"law": "suboptimal", "kind": "none", "runs": 3, "noise_seed": "random"}]}
    c = spec.expand(doc)
    crash = c.scenarios[1]["run_id"]
    with dask.config.set({"distributed.deploy.lost-worker-timeout": "10 minutes",
                          "distributed.scheduler.allowed-failures": 1}), \
            distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None,
                                     env={CRASH_ENV: crash, "PYTHONPATH": str(ROOT / "python")}) as cluster:
        with distributed.Client(cluster) as client:
            res = campaign.run(c, str(tmp_path), dist=str(dist), scheduler=client, progress=False, make_plots=False)
            # The nanny may still be restarting the worker the last run killed; closing the
            # cluster then fails in distributed ("can only join a started process").
            client.wait_for_workers(1, timeout=120)
    status = {rid: (r["status"], r["error"]) for rid, r in res.rows.items()}
    assert status[crash][0] == "error" and status[crash][1].startswith("KilledWorker"), status
    assert "://" not in status[crash][1]
    assert [status[sc["run_id"]][0] for sc in c.scenarios if sc["run_id"] != crash] == ["ok", "ok"]


@pytest.mark.slow
def test_a_dask_run_over_its_time_limit_is_an_error_row_the_others_run(tmp_path, dist):
    """A run that does not end, on a LocalCluster of 2 threads: at the campaign file's run_timeout
    (counted from its start on the worker) it is an error row; the other runs finish on the other
    thread."""
    distributed = pytest.importorskip("distributed")
    doc = {"campaign": {"name": "endless", "seed": 5, "t_end": 2.0, "run_timeout": 8},
           "set": [{"law": "suboptimal", "kind": "none", "runs": 3, "noise_seed": "random"}]}
    c = spec.expand(doc)
    hang = c.scenarios[0]["run_id"]
    t0 = time.monotonic()
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None,
                                  env={HANG_ENV: hang, "PYTHONPATH": str(ROOT / "python")}) as cluster:
        with distributed.Client(cluster) as client:
            res = campaign.run(c, str(tmp_path), dist=str(dist), scheduler=client, progress=False, make_plots=False)
    elapsed = time.monotonic() - t0
    status = {rid: (r["status"], r["error"]) for rid, r in res.rows.items()}
    assert status[hang] == ("error", "RunTimeout: still running at the per-run time limit of 8 s (run_timeout); "
                                     "its task was cancelled"), status
    assert [status[sc["run_id"]][0] for sc in c.scenarios if sc["run_id"] != hang] == ["ok", "ok"]
    assert elapsed < 120, f"{elapsed:.0f} s"


def test_a_dask_cluster_without_workers_ends_the_runs_as_error_rows(tmp_path, dist):
    """A scheduler with no worker (all died, none came back): after no_worker_timeout every run is
    an error row saying so, instead of a campaign that waits for ever."""
    distributed = pytest.importorskip("distributed")
    doc = {"campaign": {"name": "no-worker", "seed": 6, "t_end": 2.0},
           "set": [{"law": "suboptimal", "kind": "none", "runs": 3, "noise_seed": "random"}]}
    c = spec.expand(doc)
    t0 = time.monotonic()
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            res = campaign.run(c, str(tmp_path), dist=str(dist), scheduler=client, progress=False, make_plots=False,
                               no_worker_timeout=2)
    elapsed = time.monotonic() - t0
    assert {(r["status"], r["error"]) for r in res.rows.values()} == {
        ("error", "NoWorker: the Dask cluster had no worker for 2 s (no_worker_timeout)")}
    assert len(res.rows) == 3 and 2 <= elapsed < 60, elapsed
