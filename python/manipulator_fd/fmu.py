"""A thin wrapper around FMPy's FMU2Slave: variables by name, typed set/get, captured log."""

from __future__ import annotations

import functools
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)


def dist_dir() -> Path:
    """The folder of the built FMUs: $FMU_DIST, default <repository>/dist (`cargo build-fmu`)."""
    return Path(os.environ.get("FMU_DIST", Path(__file__).resolve().parents[2] / "dist"))


@functools.lru_cache(maxsize=64)
def _start_values(path: str, mtime: float) -> tuple:
    return tuple((v.name, float(v.start)) for v in read_model_description(path).modelVariables
                 if v.type == "Real" and v.causality == "parameter" and v.start is not None)


def start_values(fmu_path: str) -> dict[str, float]:
    """The Real parameters' start values of an FMU, by name: the FMU's defaults, which the
    Python side reads rather than copies."""
    path = os.path.abspath(fmu_path)
    return dict(_start_values(path, os.path.getmtime(path)))


class FmuError(Exception):
    """An FMI call that failed, with what the FMU logged about it."""


@dataclass
class LogRecord:
    """One message the FMU sent to the logger."""

    status: int
    category: str
    message: str


@dataclass
class Fmu:
    """An FMU instance with name-based access and a captured log.

    ``Fmu(path).start(params)`` instantiates, sets the parameters (by name, of any type) and
    initializes; ``set``/``get`` take lists of names; ``step`` advances one communication step.
    ``memory=False`` passes NULL allocateMemory and freeMemory, as an importer does that honours
    ``canNotUseMemoryManagementFunctions`` (fmusim).
    """

    path: str
    name: str = "instance"
    logging: bool = False
    unzipdir: str | None = None
    memory: bool = True
    log: list[LogRecord] = field(default_factory=list)

    def __post_init__(self):
        self.md = read_model_description(self.path)
        self._own_dir = self.unzipdir is None
        if self.unzipdir is None:
            self.unzipdir = extract(self.path, unzipdir=tempfile.mkdtemp(prefix="fmu_"))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )

        def _logger(env, instance, status, category, message):
            self.log.append(LogRecord(status, category.decode(), message.decode()))

        self._logger = fmi2CallbackLoggerTYPE(_logger)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = self._logger
        if self.memory:
            self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.time = 0.0

    # -- life cycle ------------------------------------------------------------------------------
    def start(self, params: dict | None = None, start_time: float = 0.0, stop_time: float | None = None):
        """Instantiate, set `params` and initialize; an FMI call that fails raises
        :class:`FmuError` with the FMU's messages."""
        try:
            self.slave.instantiate(callbacks=self._callbacks, loggingOn=self.logging)
            self.slave.setupExperiment(startTime=start_time, stopTime=stop_time)
            self.slave.enterInitializationMode()
            if params:
                self.set_many(params)
            self.slave.exitInitializationMode()
        except Exception as e:
            said = "; ".join(r.message for r in self.log if r.status >= 2)
            raise FmuError(f"{self.path}: {e}" + (f": {said}" if said else "")) from e
        self.time = start_time
        return self

    def close(self):
        """Terminate, free and remove the extracted folder we created."""
        try:
            self.slave.terminate()
        except Exception:
            pass
        self.slave.freeInstance()
        if self._own_dir:
            shutil.rmtree(self.unzipdir, ignore_errors=True)

    # -- values ----------------------------------------------------------------------------------
    def vrs(self, names):
        return [self.vars[n].valueReference for n in names]

    def set_many(self, values: dict):
        """Set variables of any type by name."""
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.slave.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                self.slave.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.slave.setBoolean([v.valueReference], [bool(value)])
            else:
                self.slave.setString([v.valueReference], [str(value)])

    def get(self, name):
        v = self.vars[name]
        if v.type == "Real":
            return self.slave.getReal([v.valueReference])[0]
        if v.type in ("Integer", "Enumeration"):
            return self.slave.getInteger([v.valueReference])[0]
        if v.type == "Boolean":
            return self.slave.getBoolean([v.valueReference])[0]
        return self.slave.getString([v.valueReference])[0]

    def step(self, h: float):
        self.slave.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h


def vector(name: str, n: int = 3) -> list[str]:
    """``vector("tau") == ["tau[1]", "tau[2]", "tau[3]"]``."""
    return [f"{name}[{i}]" for i in range(1, n + 1)]


def as_array(values) -> np.ndarray:
    return np.asarray(values, dtype=float)

