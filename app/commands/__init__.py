"""The ``lta-console`` subcommands, one module each (``train``: a package, one module a step).

Each module has ``NAME``, ``add_parser(sub)`` (its argparse sub-parser) and ``run(args) ->
int`` (the exit status); :mod:`app.cli` lists them. A new subcommand is one more module
here and one line in ``app.cli.COMMANDS``. Flags several commands share (``--rerun``, the
robot-link flags) are in :mod:`app.commands.common`.

Every value a flag takes is checked where argparse parses it, by a ``type=`` checker of
:mod:`app.commands.checks` (numbers, paths) or :mod:`app.commands.specs` (addresses, named
things) or by ``choices``: a bad one ends the command with ``--flag VALUE: why`` and exit
status 2 before it starts anything. ``tests/app/commands`` walks the parser and feeds every
flag the values its checker refuses.
"""
