"""The Python package (pyproject.toml): `pip install .` gives the `manipulator-fd` command, whose
commands are the modules' command lines."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from manipulator_fd import cli

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.timeout(300)
def test_pip_install_gives_the_manipulator_fd_command(tmp_path):
    """Installed without its dependencies (the venv has them) into a folder of its own: the
    console script lists the commands and runs one of them, whose bad input exits with 2."""
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site), str(ROOT)],
                   check=True, timeout=240, cwd=tmp_path)
    script = site / "bin" / "manipulator-fd"
    env = {**os.environ, "PYTHONPATH": str(site)}
    listed = subprocess.run([sys.executable, str(script), "--help"], env=env, capture_output=True, text=True, timeout=60)
    assert listed.returncode == 0 and all(name in listed.stdout for name in cli.COMMANDS)
    bad = subprocess.run([sys.executable, str(script), "commission", str(tmp_path / "none.csv"), "--out", "x.json"],
                         env=env, capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert bad.returncode == 2 and "--fd dist/ManipulatorFD.fmu: no such FMU" in bad.stderr


def test_every_command_is_a_module_with_a_command_line():
    import importlib

    for command, (module, _) in cli.COMMANDS.items():
        assert callable(importlib.import_module(f"manipulator_fd.{module}").main), command


def test_an_unknown_command_is_named_and_exits_with_2(capsys):
    assert cli.main(["simulate"]) == 2
    assert "unknown command 'simulate'" in capsys.readouterr().err
    assert cli.main([]) == 2 and cli.main(["--help"]) == 0
