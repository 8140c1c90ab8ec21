"""``python -m rbcad.cli``: the same as the ``rbcad`` command."""

import sys

from rbcad.cli.main import main

sys.exit(main())
