"""Every input of every ``invpend`` command, declared once (``table``: each option's value, unit, range and what it
needs or excludes; ``commands``: which command takes which, --help and docs/cli.md's options section), and the
checks made from it at the boundary (``checks``). Imports only the standard library: ``invpend --help`` and an
argument error load nothing else.
"""
