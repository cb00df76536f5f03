"""``python -m studies.cli ...`` runs the ``twinrig`` command."""
import sys

from studies.cli.main import main

sys.exit(main())
