"""``python -m tishock ...`` is the ``tishock`` command."""

import sys

from tishock.cli import main

sys.exit(main())
