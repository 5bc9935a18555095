"""``python -m alp3d_cli``."""

import sys

from alp3d_cli.main import main

sys.exit(main())
