"""The multi-platform FMUs of `cargo build-fmu --all-platforms` (issue 8), run by
scripts/test-platforms after it has built them into target/platforms/dist (not part of ./test:
the cross builds take minutes).

* every FMU carries binaries/linux64/<id>.so, binaries/win64/<id>.dll and
  binaries/aarch64-linux/<id>.so; the DLL is a PE32+ x86-64 DLL exporting exactly the FMI 2.0
  functions and importing only Windows system DLLs; the aarch64 library is an AArch64 ELF
  exporting them and needing only the C runtime (both read by `cargo build-fmu inspect`,
  tests/python/binaries.py: no binutils);
* platforms/fmi_host.c, compiled for the three platforms, runs the same coupled scenario
  (actuator-2 and sensor-3 faults, both laws) through the FMI C ABI natively, under
  qemu-aarch64 and under wine: the printed bits must be equal byte for byte, also for the
  composed ManipulatorFDSystem FMU, and equal to the FMPy master's (python/manipulator_fd);
* `fmpy validate` and `fmutool -check` find no problem in the multi-platform FMUs.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import struct
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "python"))
from binaries import FMI2_FUNCTIONS, inspect, newest_glibc  # noqa: E402

OUT = Path(os.environ.get("PLATFORMS_OUT", REPO / "target" / "platforms"))
DIST = OUT / "dist"
FMUS = sorted(p.stem for p in DIST.glob("*.fmu")) or ["ManipulatorFD", "ManipulatorFDSystem", "ManipulatorPlant"]
PLATFORMS = ["linux64", "win64", "aarch64-linux"]
#: Windows system DLLs (tools/build-fmu/src/binary.rs has the same list; api-ms-win-* are API sets).
SYSTEM_DLLS = {"advapi32.dll", "bcrypt.dll", "bcryptprimitives.dll", "kernel32.dll", "msvcrt.dll", "ntdll.dll",
               "ole32.dll", "shell32.dll", "ucrtbase.dll", "user32.dll", "userenv.dll", "ws2_32.dll"}
AARCH64_RUNTIME = {"libc.so.6", "libm.so.6", "libgcc_s.so.1", "ld-linux-aarch64.so.1"}
WINE = "/usr/lib/wine/wine64"
QEMU = ["qemu-aarch64", "-L", "/usr/aarch64-linux-gnu"]
CFLAGS = ["-O2", "-std=c11", "-Wall", "-Wextra", "-Werror"]


def run(cmd, **kw):
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=600, **kw)
    assert r.returncode == 0, f"{' '.join(map(str, cmd))} failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r.stdout


@pytest.fixture(scope="session")
def unzipped():
    """Every FMU of DIST extracted into OUT/unzipped/<name>/ (fresh)."""
    assert DIST.is_dir(), f"{DIST}: run scripts/test-platforms (it builds the FMUs first)"
    root = OUT / "unzipped"
    shutil.rmtree(root, ignore_errors=True)
    for name in FMUS:
        with zipfile.ZipFile(DIST / f"{name}.fmu") as z:
            z.extractall(root / name)
    return root


@pytest.fixture(scope="session")
def hosts():
    """platforms/fmi_host.c compiled for each platform, the wine shim next to the win64 one."""
    src = REPO / "platforms" / "fmi_host.c"
    d = OUT / "host"
    for p in PLATFORMS:
        (d / p).mkdir(parents=True, exist_ok=True)
    run(["gcc", *CFLAGS, "-D_DEFAULT_SOURCE", "-o", d / "linux64/fmi_host", src, "-ldl"])
    run(["aarch64-linux-gnu-gcc", *CFLAGS, "-D_DEFAULT_SOURCE", "-o", d / "aarch64-linux/fmi_host", src, "-ldl"])
    run(["x86_64-w64-mingw32-gcc", *CFLAGS, "-o", d / "win64/fmi_host.exe", src])
    # Test-only: ProcessPrng for wine 8.0 (platforms/wine-shim/bcryptprimitives.c). It lives next
    # to the host program, never in an FMU.
    run(["x86_64-w64-mingw32-gcc", "-O2", "-shared", "-o", d / "win64/bcryptprimitives.dll",
         REPO / "platforms/wine-shim/bcryptprimitives.c", "-ladvapi32", "-Wl,--no-insert-timestamp"])
    return {
        "linux64": [d / "linux64/fmi_host"],
        "aarch64-linux": [*QEMU, d / "aarch64-linux/fmi_host"],
        "win64": [WINE, d / "win64/fmi_host.exe"],
    }


def host_env():
    # A prefix of its own (created on first use, a few seconds); no Mono or Gecko set-up.
    env = dict(os.environ, WINEPREFIX=str(OUT / "wineprefix"), WINEDEBUG="-all", WINEDLLOVERRIDES="mscoree,mshtml=")
    env.pop("DISPLAY", None)  # a console program: no window system needed
    return env


@pytest.fixture(scope="session")
def outputs(hosts, unzipped):
    """The host's stdout per (platform, mode): mode "coupled" (plant + FD FMUs) or "system"."""
    args = {"coupled": ["unzipped/ManipulatorPlant", "unzipped/ManipulatorFD"],
            "system": ["--system", "unzipped/ManipulatorFDSystem"]}
    out = {}
    for platform, cmd in hosts.items():
        for mode, a in args.items():
            out[platform, mode] = run([*cmd, *a], cwd=OUT, env=host_env())
    return out


@pytest.mark.parametrize("name", FMUS)
def test_every_fmu_carries_the_three_platforms(name):
    with zipfile.ZipFile(DIST / f"{name}.fmu") as z:
        binaries = sorted(n for n in z.namelist() if n.startswith("binaries/"))
    assert binaries == sorted([f"binaries/linux64/{name}.so", f"binaries/win64/{name}.dll",
                               f"binaries/aarch64-linux/{name}.so"])


@pytest.mark.parametrize("name", FMUS)
def test_the_dll_exports_the_fmi2_functions_and_imports_only_system_dlls(unzipped, name):
    info = inspect(unzipped / name / f"binaries/win64/{name}.dll")
    assert (info["format"], info["machine"], info["kind"]) == (["PE"], ["x86-64"], ["shared library"])
    assert info["export"] == FMI2_FUNCTIONS
    imports = info["needed"]
    print(f"{name}.dll imports {', '.join(imports)}")
    assert imports and all(d.lower() in SYSTEM_DLLS or d.lower().startswith("api-ms-win-") for d in imports), imports


@pytest.mark.parametrize("name", FMUS)
def test_the_aarch64_library_exports_the_fmi2_functions_and_needs_only_the_c_runtime(unzipped, name):
    info = inspect(unzipped / name / f"binaries/aarch64-linux/{name}.so")
    assert (info["format"], info["machine"], info["kind"]) == (["ELF"], ["aarch64"], ["shared library"])
    needed = set(info["needed"])
    assert needed <= AARCH64_RUNTIME, needed
    assert info["export"] == FMI2_FUNCTIONS
    glibc = newest_glibc(info)
    print(f"{name}.so (aarch64) needs {sorted(needed)}, GLIBC_{'.'.join(map(str, glibc))}")
    assert glibc <= (2, 34)


def first_difference(a: str, b: str) -> str:
    for i, (x, y) in enumerate(zip(a.splitlines(), b.splitlines())):
        if x != y:
            return f"line {i + 1}:\n  linux64: {x}\n  other:   {y}"
    return f"lengths {len(a)} and {len(b)}"


@pytest.mark.parametrize("platform", ["aarch64-linux", "win64"])
@pytest.mark.parametrize("mode", ["coupled", "system"])
def test_the_outputs_are_bit_identical_to_linux64(outputs, platform, mode):
    want, got = outputs["linux64", mode], outputs[platform, mode]
    assert want.count("\nrun ") == 3 and len(want.splitlines()) == 4 * 72
    assert got == want, f"{platform} ({mode}) differs from linux64 at {first_difference(want, got)}"


def test_the_composed_fmu_computes_what_the_coupled_pair_does(outputs):
    assert outputs["linux64", "system"] == outputs["linux64", "coupled"], \
        first_difference(outputs["linux64", "coupled"], outputs["linux64", "system"])


def runs(text: str) -> dict[str, list[list[str]]]:
    out, cur = {}, None
    for line in text.splitlines():
        if line.startswith("run "):
            cur = out.setdefault(line[4:], [])
        else:
            cur.append(line.split())
    return out


def real(hex_bits: str) -> float:
    return struct.unpack("<d", struct.pack("<Q", int(hex_bits, 16)))[0]


def test_the_scenario_detects_and_isolates_both_faults(outputs):
    """What is compared is a working diagnosis: fault = 2 (actuator 2) and 6 (sensor 3) after
    the onset at 4 s, nothing before."""
    for name, rows in runs(outputs["linux64", "coupled"]).items():
        want = 2 if name.startswith("actuator") else 6
        final = rows[-1]
        assert int(final[0]) == 7000 and int(final[12]) == want, (name, final)
        assert 4.0 < real(final[13]) < 4.3, (name, final)
        assert all(int(r[12]) == 0 for r in rows if int(r[0]) <= 4000), name


def bits(x: float) -> str:
    return f"{struct.unpack('<Q', struct.pack('<d', float(x)))[0]:016x}"


def test_the_c_host_computes_what_the_fmpy_master_does(outputs):
    """The same scenario through python/manipulator_fd/master.py (FMPy, the linux64 binaries),
    printed as the host prints it: the C host is an ordinary importer, not a special case."""
    sys.path.insert(0, str(REPO / "python"))
    from manipulator_fd.master import simulate

    lines = []
    for law in (1, 2):
        for name, kind, joint, value in (("actuator 2 -20 N.m", 1, 2, -20.0),
                                         ("sensor 3 +11 deg", 2, 3, math.radians(11.0))):
            r = simulate(str(DIST / "ManipulatorPlant.fmu"), str(DIST / "ManipulatorFD.fmu"), t_end=7.0,
                         plant_params={"fault_kind": kind, "fault_joint": joint, "fault_value": value,
                                       "fault_time": 4.0},
                         fd_params={"law": law})
            lines.append(f"run {name} law {law}")
            for k in range(0, 7001, 100):
                reals = [r[f"{v}[{i}]"][k] for v in ("tau", "q_meas", "dtau_hat") for i in (1, 2, 3)]
                flags = ["".join(str(int(r[f"{v}[{i}]"][k])) for i in (1, 2, 3)) for v in ("r_tau", "r_q")]
                lines.append(f"{k:5d} " + " ".join(map(bits, reals)) + f" {flags[0]} {flags[1]} "
                             f"{int(r['fault'][k])} {bits(r['t_fault'][k])}")
    fmpy = "\n".join(lines) + "\n"
    assert fmpy == outputs["linux64", "coupled"], first_difference(outputs["linux64", "coupled"], fmpy)


@pytest.mark.parametrize("name", FMUS)
def test_fmpy_validate_finds_no_problem(name):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(DIST / f"{name}.fmu")) == []
    cli = Path(sys.executable).parent / "fmpy"
    assert "No problems found" in run([cli, "validate", DIST / f"{name}.fmu"])


@pytest.mark.parametrize("name", FMUS)
def test_fmutool_finds_it_compliant(name):
    fmutool = Path(sys.executable).parent / "fmutool"
    out = run([fmutool, "-input", DIST / f"{name}.fmu", "-check"])
    assert "This FMU seems to be compliant with FMI-2.0." in out, out
    assert "No semantic error against the FMI-2 standard." in out, out
    assert not re.search(r"^(ERROR|WARNING)", out, re.M), out
