"""``python -m herdstudio`` runs the command line."""

from herdstudio.cli import main

raise SystemExit(main())
