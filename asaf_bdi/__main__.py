"""``python -m asaf_bdi``: the same as the ``asaf-bdi`` command."""

import sys

from .cli import main

sys.exit(main())
