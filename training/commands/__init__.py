"""One module per ``biped`` command (``training/cli.py`` lists them): each defines
``add_arguments(parser)`` and ``run(args) -> int``, parses, and calls the library."""
