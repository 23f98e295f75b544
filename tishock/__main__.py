"""``python -m tishock ...`` is the ``tishock`` command."""

import sys

from tishock.commands.cli import main

sys.exit(main())
