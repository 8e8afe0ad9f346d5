"""``python -m virtual_borders.cli``: the same as ``vborders``."""

import sys

from virtual_borders.cli.app import main

sys.exit(main())
