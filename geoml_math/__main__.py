"""``python -m geoml_math``: the ``geoml-math`` command."""

import sys

from geoml_math.cli import main

if __name__ == "__main__":  # pragma: no branch
    sys.exit(main())
