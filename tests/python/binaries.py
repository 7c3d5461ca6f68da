"""The built libraries as `cargo build-fmu inspect` reads them (tools/build-fmu/src/binary.rs, the
packager's own check, with the `object` crate): format, machine, exports, needed libraries and
symbol versions of an ELF or PE file, on any host and without binutils. Used by
test_packaging.py and tests/platforms."""

from __future__ import annotations

import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

FMI2_FUNCTIONS = sorted(
    "fmi2" + n
    for n in """GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment
    EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean GetString
    SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate SerializedFMUstateSize
    SerializeFMUstate DeSerializeFMUstate GetDirectionalDerivative SetRealInputDerivatives
    GetRealOutputDerivatives DoStep CancelStep GetStatus GetRealStatus GetIntegerStatus GetBooleanStatus
    GetStringStatus""".split()
)


def inspect(path) -> dict[str, list[str]]:
    """What `cargo build-fmu inspect` prints for `path`, by key: "format", "machine" and "kind"
    (one value each), "export" (sorted), "needed" (in file order), "version" (ELF only)."""
    cmd = ["cargo", "build-fmu", "inspect", str(path)]
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr[-3000:]}"
    info: dict[str, list[str]] = {"export": [], "needed": [], "version": []}
    lines = r.stdout.splitlines()
    assert lines[0] == f"file {path}", lines[:1]
    for line in lines[1:]:
        key, _, value = line.partition(" ")
        info.setdefault(key, []).append(value)
    return info


def newest_glibc(info: dict[str, list[str]]) -> tuple[int, ...]:
    """The newest GLIBC_x.y symbol version the library needs, as numbers."""
    return max(tuple(map(int, v.removeprefix("GLIBC_").split("."))) for v in info["version"]
               if v.startswith("GLIBC_"))
