"""``python -m fcbt.cli``: the ``fcbt`` command."""

import sys

from fcbt.cli.main import main

sys.exit(main())
