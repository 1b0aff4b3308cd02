"""Build softland's API reference with pdoc (the ``docs`` extra): ``python docs/api.py OUT``.

Every module of the package is documented, not only what ``softland.__all__`` lists.
"""

import pkgutil
import sys
from pathlib import Path

import pdoc

import softland


def modules() -> list[str]:
    """Every module but a package's ``__main__`` (``python -m softland.zoo``), which runs its command when imported."""
    return ["softland", *sorted(m.name for m in pkgutil.walk_packages(softland.__path__, "softland.") if not m.name.endswith(".__main__"))]


if __name__ == "__main__":
    pdoc.pdoc(*modules(), output_directory=Path(sys.argv[1] if len(sys.argv) > 1 else "docs/api"))
