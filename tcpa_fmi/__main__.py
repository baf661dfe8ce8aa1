"""``python -m tcpa_fmi`` runs the tcpa-fmi command line."""

import sys

from tcpa_fmi.orchestration.cli import main

if __name__ == "__main__":
    sys.exit(main())
