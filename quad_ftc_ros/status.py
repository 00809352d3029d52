"""Exit statuses of every command and node of the package, defined once."""

EXIT_OK = 0           # done
EXIT_FAILED = 1       # a node failed or a check of the run did not pass
EXIT_BAD_INPUT = 2    # a user mistake: a bad file, option or parameter; nothing was started
EXIT_INTERRUPTED = 130  # SIGINT or SIGTERM
