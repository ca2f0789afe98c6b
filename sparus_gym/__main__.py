"""``python -m sparus_gym``: the ``sparus-gym`` command line."""

from sparus_gym.cli import main

raise SystemExit(main())
