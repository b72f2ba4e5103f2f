"""``python -m tests.fuzz``: see :mod:`tests.fuzz.run`."""

from tests.fuzz.run import main

raise SystemExit(main())
