"""User-facing errors: the CLI prints their message on one line, without a stack trace."""


class PrpdError(Exception):
    """A bad input or unusable file, reported to the user as one line naming the bad value."""
