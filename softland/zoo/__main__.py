"""``python -m softland.zoo``: :func:`softland.zoo.cli.main`."""

import sys

from softland.zoo.cli import main

sys.exit(main())
