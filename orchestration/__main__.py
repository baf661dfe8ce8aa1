"""``python -m orchestration`` runs the tcpa-fmi command line."""

import sys

from orchestration.cli import main

sys.exit(main())
