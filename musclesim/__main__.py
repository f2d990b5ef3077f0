"""``python -m musclesim`` = the ``musclesim`` command."""

import sys

from musclesim.cli import main

sys.exit(main())
