"""Fixtures for the FMPy tests of the built FMUs (build them first with `cargo build-fmu`)."""

import os
import shutil
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy import calloc, free


@pytest.fixture(scope="session")
def repo_root():
    return Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def dist(repo_root):
    """The folder of the built FMUs: $FMU_DIST, default <repo>/dist."""
    return Path(os.environ.get("FMU_DIST", repo_root / "dist"))


def _fmu(dist, name):
    path = dist / f"{name}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} not found: run cargo build-fmu first", pytrace=False)
    return str(path)


@pytest.fixture(scope="session")
def plant_fmu(dist):
    """Path of dist/ManipulatorPlant.fmu (fails, never skips, when it has not been built)."""
    return _fmu(dist, "ManipulatorPlant")


@pytest.fixture(scope="session")
def plant_md(plant_fmu):
    return read_model_description(plant_fmu)


@pytest.fixture(scope="session")
def plant_dir(plant_fmu):
    """The plant FMU extracted once per session."""
    d = extract(plant_fmu)
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="session")
def vr(plant_md):
    """Value reference by variable name."""
    return {v.name: v.valueReference for v in plant_md.modelVariables}


class LogCapture:
    """fmi2CallbackFunctions whose logger records what the FMU sends.

    `messages` holds (status, category, message) tuples, decoded; FMPy's own printLogMessage
    receives the same five arguments (the FMU passes no variadic ones).
    """

    def __init__(self):
        self.messages = []

        def logger(env, instance_name, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        # Keep the ctypes function objects alive as long as the FMU may call them.
        self._logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

    def text(self):
        return "\n".join(m for _, _, m in self.messages)

    def clear(self):
        self.messages.clear()


@pytest.fixture
def log_capture():
    return LogCapture()


@pytest.fixture
def new_plant(plant_dir, plant_md):
    """Factory of FMU2Slave instances of the plant from the shared extracted folder, each with its
    own LogCapture: `fmu, log = new_plant("name")`. Instances are freed at teardown."""
    created = []

    def make(name="plant", logging_on=False):
        fmu = FMU2Slave(
            guid=plant_md.guid,
            unzipDirectory=plant_dir,
            modelIdentifier=plant_md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        log = LogCapture()
        fmu.instantiate(callbacks=log.callbacks, loggingOn=logging_on)
        created.append((fmu, log))
        return fmu, log

    yield make
    for fmu, _ in created:
        fmu.freeInstance()


@pytest.fixture(scope="session")
def fd_fmu(dist):
    """Path of dist/ManipulatorFD.fmu."""
    return _fmu(dist, "ManipulatorFD")


# The Python side of the project (master, scenarios, metrics) lives in python/.
import sys  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "python"))


@pytest.fixture(scope="session")
def system_fmu(dist):
    """Path of dist/ManipulatorFDSystem.fmu (plant + FD in one FMU)."""
    return _fmu(dist, "ManipulatorFDSystem")


# Commissioning (test_identify.py, test_commission.py): one drawn plant and its excitation log.
#: Seed of the drawn plant: m, lc, I, Jm, Fv, Fc each off by an independent uniform +-20 %.
DRAWN_PLANT_SEED = 7


@pytest.fixture(scope="session")
def drawn_plant():
    """Plant start values of a robot whose m, lc, I, Jm, Fv, Fc are each off by an independent
    uniform +-20 % from the FD's nominal model (identify.drawn_plant, fixed seed)."""
    from manipulator_fd.identify import drawn_plant as draw

    return draw(DRAWN_PLANT_SEED)


@pytest.fixture(scope="session")
def excitation_log(plant_fmu, drawn_plant, tmp_path_factory):
    """Path of a CSV log of 60 s of the drawn plant on trajectory = 2, default noise (as
    `commission --plant` records it)."""
    from manipulator_fd.identify import record_excitation

    path = tmp_path_factory.mktemp("commissioning") / "excitation.csv"
    return record_excitation(plant_fmu, str(path), drawn_plant, duration=60.0)
