"""Error types shared by the library and the command line.

`InputError` is bad input from a user (a file, a field, a job): the CLI prints its
message on stderr and exits with status 2. Anything else is an internal failure
(exit status 1).
"""


class InputError(ValueError):
    """Bad user input; the message names the file and the field, job or line."""
