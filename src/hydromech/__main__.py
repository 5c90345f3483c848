"""``python -m hydromech``: the ``hydromech`` command line (see hydromech.cli)."""
import sys

from .cli import main

sys.exit(main())
