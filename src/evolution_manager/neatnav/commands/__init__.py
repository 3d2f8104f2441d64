"""One module per `neatnav` subcommand, each exposing `add_arguments(parser)` and `run(args) -> int`."""
