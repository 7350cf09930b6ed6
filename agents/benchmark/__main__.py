"""``python -m agents.benchmark``: see :mod:`agents.benchmark.cli`."""

from .cli import main

raise SystemExit(main())
