"""The project's one command line, ``manipulator-fd COMMAND [ARGS]`` (the console script of
pyproject.toml; ``python -m manipulator_fd`` is the same). Each command is a module's own command
line, also reachable as ``python -m manipulator_fd.MODULE``; ``manipulator-fd COMMAND --help``
lists its options."""

from __future__ import annotations

import importlib
import sys

#: Command -> (module, what it does).
COMMANDS = {
    "demo": ("demo", "the paper's scenarios through the coupled FMUs, a table and the plots"),
    "identify": ("identify", "the 3-link's model from a fault-free log"),
    "commission": ("commission", "an FD's model and thresholds from a fault-free log (3-link or any chain)"),
    "calibrate": ("calibrate", "the 3-link FD's thresholds from fault-free runs of its plant"),
    "campaign": ("campaign.__main__", "a fault-injection campaign (TOML) on local processes or Dask"),
    "arm": ("arm", "a robot FD's thresholds from runs of its chain plant (calibrate), or its diagnosis (diagnose)"),
    "robots": ("robots", "write a shipped robot's URDF and side file (ur5, panda)"),
    "container": ("container", "the plant and FD FMUs in one container FMU"),
    "mujoco": ("mujoco_plant", "an arm in MuJoCo: a fault-free log (record), or coupled with its FD FMU (run)"),
}


def usage() -> str:
    width = max(map(len, COMMANDS))
    rows = "\n".join(f"  {name:<{width}}  {what}" for name, (_, what) in COMMANDS.items())
    return f"usage: manipulator-fd COMMAND [ARGS]   (manipulator-fd COMMAND --help)\n\ncommands:\n{rows}\n"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print(usage(), end="")
        return 0 if argv else 2
    command, rest = argv[0], argv[1:]
    if command not in COMMANDS:
        print(f"manipulator-fd: unknown command {command!r}\n{usage()}", end="", file=sys.stderr)
        return 2
    module = importlib.import_module(f"manipulator_fd.{COMMANDS[command][0]}")
    try:
        code = module.main(rest)
    except SystemExit as e:  # argparse's --help and usage errors
        code = e.code
    return code if isinstance(code, int) else (0 if code is None else 1)


if __name__ == "__main__":
    raise SystemExit(main())
