"""``python -m sparus_gym``: the ``sparus-gym`` command line."""

from .cli import main

raise SystemExit(main())
