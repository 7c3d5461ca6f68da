"""The Python package (pyproject.toml): `pip install .` gives the `manipulator-fd` command, one
package (manipulator_fd/cli/, one module per command) over library modules that parse no
arguments; `python -m manipulator_fd.MODULE` is an alias of its command."""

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


PACKAGE = ROOT / "python" / "manipulator_fd"


def test_every_command_is_a_cli_module_whose_help_exits_with_0(capsys):
    """Each command of COMMANDS has its module cli/<command>.py with `parser` and `run`, its
    library module ends with the alias `python -m manipulator_fd.<module>`, and `manipulator-fd
    <command> --help` (argparse's SystemExit turned into the return code) exits with 0."""
    import importlib

    for command, (module, _) in cli.COMMANDS.items():
        mod = importlib.import_module(f"manipulator_fd.cli.{command}")
        assert callable(mod.parser) and callable(mod.run) and mod.__doc__, command
        assert mod.parser().prog == f"manipulator-fd {command}", command
        library = PACKAGE / (module.replace(".", "/") + ("/__main__.py" if (PACKAGE / module).is_dir() else ".py"))
        assert f'main(["{command}", *sys.argv[1:]])' in library.read_text(), library
        assert cli.main([command, "--help"]) == 0, command
        assert capsys.readouterr().out.startswith(f"usage: manipulator-fd {command} "), command
    assert sorted(p.stem for p in (PACKAGE / "cli").glob("*.py") if p.stem != "__init__") == sorted(cli.COMMANDS)


def test_no_module_outside_cli_imports_argparse():
    """The library modules parse no arguments: only manipulator_fd/cli/ imports argparse."""
    import re

    found = [str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
             if "cli" not in p.relative_to(PACKAGE).parts[:1]
             and re.search(r"^\s*(import argparse|from argparse import)", p.read_text(), re.M)]
    assert not found, found
    assert all("import argparse" in (PACKAGE / "cli" / f"{c}.py").read_text() for c in cli.COMMANDS)


def test_an_unknown_command_is_named_and_exits_with_2(capsys):
    assert cli.main(["simulate"]) == 2
    assert "unknown command 'simulate'" in capsys.readouterr().err
    assert cli.main([]) == 2 and cli.main(["--help"]) == 0


def test_a_file_or_value_the_user_got_wrong_is_one_line_and_exit_2(tmp_path, capsys):
    """No traceback for a user's error: the command, the file or the value, exit code 2."""
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("[campaign\n")
    cases = [(["campaign", str(tmp_path / "none.toml")], "none.toml: No such file or directory"),
             (["campaign", str(bad_toml)], "manipulator-fd campaign: "),
             (["container", "--start", "law"], "--start 'law': expected NAME=VALUE"),
             (["demo", "--dist", str(tmp_path)], "ManipulatorFD.fmu: No such file or directory")]
    for argv, message in cases:
        assert cli.main(argv) == 2, argv
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err, (argv, err)
