"""The commands of ``diffwear``, each a function of plain, typed arguments (the config's path, the output folder,
the flags' values) from its inputs to its outputs and its exit status, in the one order of runs.workflow: the
command line (cli) parses the flags and calls them, and Python calls them alike::

    from diffwear_ti.commands.options import RunOptions
    from diffwear_ti.commands.run import cmd_run

    status = cmd_run("study.toml", RunOptions(out="out", overwrite=True))

This package's ``__init__`` imports nothing: :mod:`.start` (the figure workers, then Taichi and the commands under
held interrupts) and :mod:`.init` (no Taichi) are what the command line imports before it knows the command."""
