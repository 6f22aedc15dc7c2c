"""The command line's exit statuses, declared once (the README's "Exit status" says what each means)."""

EXIT_BAD_INPUT = 2
"""Bad input: a config, a file or a flag refused with one message, before anything ran or was written."""
EXIT_RUNAWAY = 3
"""A variant ran away from the model's validity before its answer (its first limit broken)."""
EXIT_INTERRUPTED = 130
"""Ctrl-C: the completed steps are in the checkpoint, and --resume goes on from them (128 + SIGINT)."""
