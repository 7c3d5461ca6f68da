"""``python -m manipulator_fd COMMAND [ARGS]``: the ``manipulator-fd`` command line."""

from .cli import main

raise SystemExit(main())
