"""``python -m musclesim`` = the ``musclesim`` command."""

import sys

from musclesim.app.cli import main

sys.exit(main())
