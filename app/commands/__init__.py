"""The ``lta-console`` subcommands, one module each.

Each module has ``NAME``, ``add_parser(sub)`` (its argparse sub-parser) and ``run(args) ->
int`` (the exit status); :mod:`app.cli` lists them. A new subcommand is one more module
here and one line in ``app.cli.COMMANDS``. Flags several commands share (``--rerun``, the
robot-link flags) are in :mod:`app.commands.common`.
"""
