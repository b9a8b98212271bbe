"""``python -m gtctlc.cli``: the same as the ``gtctlc`` console script."""

import sys

from gtctlc.cli import main

sys.exit(main())
