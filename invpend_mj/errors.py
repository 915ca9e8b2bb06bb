"""Errors raised for bad input: the CLI prints them as one line and exits with status 2."""


class InputError(ValueError):
    """Bad user input (file, field or value), with a message naming it and what was expected."""


class ModelError(InputError):
    """An MJCF file that cannot be used as asked; the message names the file and the fix."""


class ChainError(ModelError):
    """A cart that carries a chain of links where a single pendulum's joints are looked for (the chain is then
    taken whole: ``extract.find_chain``)."""
