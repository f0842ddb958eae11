"""``python -m quadpayload``: the command line (see :mod:`quadpayload.cli`)."""

import sys

from .cli import main

sys.exit(main())
