"""One module per ``meshgrasp`` subcommand: ``add_parser(subparsers)`` and ``run(args)``."""
