"""``python -m slamfd``: the ``slamfd`` command."""

import sys

from slamfd.cli import main

sys.exit(main())
