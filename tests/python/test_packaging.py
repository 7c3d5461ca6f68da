"""What a user gets in dist/: reproducible FMUs whose binaries export exactly the FMI 2.0
Co-Simulation functions and need nothing beyond the C runtime."""

import hashlib
import os
import re
import subprocess
import zipfile

import pytest
from binaries import FMI2_FUNCTIONS, inspect, newest_glibc

FMUS = ["ManipulatorPlant", "ManipulatorFD", "ManipulatorFDSystem"]


def sha256(path):
    return hashlib.sha256(open(path, "rb").read()).hexdigest()


@pytest.fixture(scope="module")
def rebuilt(repo_root, tmp_path_factory):
    """The FMUs built a second time into a fresh folder."""
    out = tmp_path_factory.mktemp("dist2")
    subprocess.run(["cargo", "build-fmu", "--out", str(out)], cwd=repo_root, check=True)
    return out


@pytest.mark.parametrize("name", FMUS)
def test_building_twice_gives_byte_identical_fmus(dist, rebuilt, name):
    assert sha256(dist / f"{name}.fmu") == sha256(rebuilt / f"{name}.fmu")


def test_building_twice_gives_a_byte_identical_ssp(dist, rebuilt):
    assert sha256(dist / "ManipulatorFD.ssp") == sha256(rebuilt / "ManipulatorFD.ssp")


@pytest.mark.parametrize("name", FMUS)
def test_the_fmu_layout(dist, name):
    with zipfile.ZipFile(dist / f"{name}.fmu") as z:
        names = set(z.namelist())
    assert {"modelDescription.xml", f"binaries/linux64/{name}.so", "documentation/index.html"} <= names


@pytest.mark.parametrize("name", FMUS)
def test_the_binary_exports_the_fmi2_functions_and_needs_only_the_c_runtime(dist, tmp_path, name):
    with zipfile.ZipFile(dist / f"{name}.fmu") as z:
        so = z.extract(f"binaries/linux64/{name}.so", tmp_path)
    info = inspect(so)
    assert (info["format"], info["machine"], info["kind"]) == (["ELF"], ["x86-64"], ["shared library"])
    assert info["export"] == FMI2_FUNCTIONS
    assert set(info["needed"]) <= {"libgcc_s.so.1", "libm.so.6", "libc.so.6", "ld-linux-x86-64.so.2"}, info["needed"]
    glibc = newest_glibc(info)
    print(f"{name}.so needs {sorted(info['needed'])}, GLIBC_{'.'.join(map(str, glibc))}")
    assert glibc <= (2, 34)


def test_the_documentation_lists_every_variable(dist):
    from fmpy import read_model_description

    for name in FMUS:
        md = read_model_description(str(dist / f"{name}.fmu"))
        with zipfile.ZipFile(dist / f"{name}.fmu") as z:
            html = z.read("documentation/index.html").decode()
        for v in md.modelVariables:
            assert v.name in html, f"{name}: {v.name} missing from documentation/index.html"


def test_the_fd_documentation_has_the_equations_and_the_readings(dist):
    with zipfile.ZipFile(dist / "ManipulatorFD.fmu") as z:
        html = z.read("documentation/index.html").decode()
    assert "<h2>Equations</h2>" in html and "<h2>Readings of the paper</h2>" in html
    for n in [1, 3, 4, 5, 7, 8, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24]:
        assert f"({n})" in html, f"equation ({n}) missing"
    assert html.count("<li><strong>") >= 8  # the eight readings
    with zipfile.ZipFile(dist / "ManipulatorPlant.fmu") as z:
        assert "<h2>Equations</h2>" in z.read("documentation/index.html").decode()


@pytest.mark.parametrize("name", FMUS)
def test_fmpy_validate_finds_no_problem(dist, name):
    from fmpy.validation import validate_fmu

    assert validate_fmu(os.path.join(dist, f"{name}.fmu")) == []


@pytest.mark.parametrize("name", FMUS)
def test_fmu_manipulation_toolbox_finds_it_compliant(dist, name):
    """An independent checker (package fmu-manipulation-toolbox): generic conformity and the
    semantic checks against FMI 2.0, with no error or warning line."""
    import sys

    fmutool = os.path.join(os.path.dirname(sys.executable), "fmutool")
    r = subprocess.run([fmutool, "-input", os.path.join(dist, f"{name}.fmu"), "-check"],
                       capture_output=True, text=True, timeout=120)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "This FMU seems to be compliant with FMI-2.0." in out, out
    assert "No semantic error against the FMI-2 standard." in out, out
    assert not re.search(r"^(ERROR|WARNING)", out, re.M), out
