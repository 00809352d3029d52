"""Exit statuses of every command and node of the package, defined once, and the way `quad-ftc
run` tells the user how a run went wrong."""

import sys

EXIT_OK = 0           # done
EXIT_FAILED = 1       # a node failed or a check of the run did not pass
EXIT_BAD_INPUT = 2    # a user mistake: a bad file, option or parameter; nothing was started
EXIT_INTERRUPTED = 130  # SIGINT or SIGTERM


def run_notice(text: str) -> None:
    """One line on stderr from `quad-ftc run`, named so, like every line the user reads
    about a failure (the nodes' own lines name the node)."""
    print(f'quad-ftc run: {text}', file=sys.stderr, flush=True)
