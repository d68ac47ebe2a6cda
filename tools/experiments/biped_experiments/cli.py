"""gflags-style command lines for the scripts: --name=value flags, and a bad
flag is one line on stderr naming it, exit 2 (docs/conventions.md §8, the
tools' exit codes)."""
import argparse
import os
import sys

EXIT_USAGE = 2


def flag_error(flag, why):
    """Reports a bad flag value on one line and exits 2."""
    print(f"{os.path.basename(sys.argv[0])}: --{flag}: {why}", file=sys.stderr)
    sys.exit(EXIT_USAGE)


class FlagParser(argparse.ArgumentParser):
    """argparse without abbreviations (gflags has none), whose errors are one
    line naming the flag ('unrecognized arguments: --x=1', 'argument --jobs:
    invalid int value: ...'), exit 2."""

    def __init__(self, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(**kwargs)

    def error(self, message):
        print(f"{os.path.basename(sys.argv[0])}: {message}", file=sys.stderr)
        sys.exit(EXIT_USAGE)


def positive_list(flag, text):
    """A comma-separated list of finite numbers > 0, or flag_error."""
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        flag_error(flag, f"'{text}' is not a comma-separated list of numbers")
    if any(not 0 < v < float("inf") for v in values):
        flag_error(flag, "every value must be a finite number > 0")
    return values


def at_least_one(flag, value):
    """value, or flag_error when it is < 1 (--jobs, --seeds)."""
    if value < 1:
        flag_error(flag, "must be >= 1")
    return value
