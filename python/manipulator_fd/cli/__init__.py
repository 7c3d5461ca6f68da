"""The project's one command line, ``manipulator-fd COMMAND [ARGS]`` (the console script of
pyproject.toml; ``python -m manipulator_fd`` is the same). Each command is one module of this
package, ``cli/<command>.py``: its ``parser()`` (the options) and ``run(args)`` (the output and
the exit code) over the library module that does the work, which parses no arguments;
``python -m manipulator_fd.MODULE`` stays an alias of its command. ``manipulator-fd COMMAND
--help`` lists a command's options."""

from __future__ import annotations

import importlib
import json
import sys
import tomllib

#: What a user's input can make the library raise: bad JSON or TOML, a value the library
#: refuses. Reported as one line and exit code 2, like an option argparse refuses.
UserError = (json.JSONDecodeError, tomllib.TOMLDecodeError, ValueError)

#: Command -> (the library module it runs, also ``python -m manipulator_fd.<module>``; what it
#: does). The command's own module is ``manipulator_fd.cli.<command>``.
COMMANDS = {
    "demo": ("demo", "the paper's scenarios through the coupled FMUs, a table and the plots"),
    "identify": ("identify", "the 3-link's model from a fault-free log"),
    "commission": ("commission", "an FD's model and thresholds from a fault-free log (3-link or any chain)"),
    "calibrate": ("calibrate", "the 3-link FD's thresholds from fault-free runs of its plant"),
    "campaign": ("campaign", "a fault-injection campaign (TOML) on local processes or Dask"),
    "arm": ("arm", "a robot FD's thresholds from runs of its chain plant (calibrate), or its diagnosis (diagnose)"),
    "robots": ("robots", "write a shipped robot's URDF and side file (ur5, panda)"),
    "container": ("container", "the plant and FD FMUs in one container FMU"),
    "mujoco": ("mujoco_plant", "an arm in MuJoCo: a fault-free log (record), or coupled with its FD FMU (run)"),
}


def usage() -> str:
    width = max(map(len, COMMANDS))
    rows = "\n".join(f"  {name:<{width}}  {what}" for name, (_, what) in COMMANDS.items())
    return f"usage: manipulator-fd COMMAND [ARGS]   (manipulator-fd COMMAND --help)\n\ncommands:\n{rows}\n"


def command(name: str):
    """The module of command `name` (its ``parser`` and ``run``), imported on first use."""
    return importlib.import_module(f"{__name__}.{name}")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print(usage(), end="")
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"manipulator-fd: unknown command {name!r}\n{usage()}", end="", file=sys.stderr)
        return 2
    cmd = command(name)
    try:
        code = cmd.run(cmd.parser().parse_args(rest))
    except SystemExit as e:  # argparse's --help and usage errors
        code = e.code
    except OSError as e:  # a file the user named that cannot be read or written
        print(f"manipulator-fd {name}: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        return 2
    except UserError as e:
        print(f"manipulator-fd {name}: {e}", file=sys.stderr)
        return 2
    return code if isinstance(code, int) else (0 if code is None else 1)

