"""``python -m syncpath``: the command line (see :mod:`syncpath.cli`)."""

from .cli import main

raise SystemExit(main())
