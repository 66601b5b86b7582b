"""``python -m ubetcli``: the ``ubet`` command line."""

import sys

from .main import main

sys.exit(main())
