"""The ``zap`` command line: one subcommand module per stage of the data flow."""
