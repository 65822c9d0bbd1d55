"""``python -m dobsim.orchestrator.check``: the checker's command (the dynamic smoke run's child)."""
import sys

from dobsim.orchestrator.check.checker import main

sys.exit(main())
