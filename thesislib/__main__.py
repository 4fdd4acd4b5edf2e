"""``python -m thesislib``: see :mod:`thesislib.cli`."""

import sys

from .cli import main

sys.exit(main())
