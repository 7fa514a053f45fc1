"""The parts every command line of the package shares.

The study's command (:mod:`sklearn_qann.study`) and the robot's commands
(:mod:`sklearn_qann.identify`) build their parsers from these; this module
imports nothing from the package.
"""

import argparse

__all__ = ["CommandError", "OneLineParser", "typed"]


class OneLineParser(argparse.ArgumentParser):
    """argparse with its ``prog: error: ...`` line and status 2, no usage."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


class CommandError(Exception):
    """A problem with the user's input: one line, exit status 2."""


def typed(convert, ok, requirement):
    """An argparse type: ``convert`` the text, then require ``ok(value)``.

    Parameters
    ----------
    convert : callable
        ``int``, ``float``...: raises ``ValueError`` on bad text.
    ok : callable
        The condition on the converted value.
    requirement : str
        What the error says, e.g. ``"must be an integer >= 10"``.

    Examples
    --------
    >>> import argparse
    >>> from sklearn_qann._cli import typed
    >>> seed = typed(int, lambda v: v >= 0, "must be an integer >= 0")
    >>> seed("3")
    3
    >>> try:
    ...     seed("-1")
    ... except argparse.ArgumentTypeError as err:
    ...     print(err)
    must be an integer >= 0, got '-1'
    """

    def parse(text):
        try:
            value = convert(text)
        except ValueError:
            value = None
        if value is None or not ok(value):
            raise argparse.ArgumentTypeError(f"{requirement}, got {text!r}")
        return value

    return parse
