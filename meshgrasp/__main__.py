"""``python -m meshgrasp`` runs the command line."""

from meshgrasp.cli import main

raise SystemExit(main())
