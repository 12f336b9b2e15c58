"""The base class of every error fcbt raises on purpose: catch ``FcbtError`` to handle them all."""


class FcbtError(Exception):
    """An fcbt error: bad input, a failed check or an unusable device, with a message that says what and where."""


class UsageError(FcbtError, ValueError):
    """A command was given options that cannot work together or paths of the wrong kind; the message says which."""
