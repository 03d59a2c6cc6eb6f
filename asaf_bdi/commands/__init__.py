"""The ``asaf-bdi`` commands, one module each: ``add(sub)`` adds the command's parser to
the CLI's subparsers, and the parser's ``func`` runs it."""
