"""Error and warning types shared by every harvib package.

Every error a user can cause (a bad file, a bad model key, a bad option) is a ``HarvibError``
subclass that names the file, line or key; the CLI turns it into a message on stderr and exit
code 2. Warnings are ``HarvibWarning`` subclasses so callers can filter them.
"""


class HarvibError(Exception):
    """Bad input: the message names the file, line or key and what was expected."""


class HarvibWarning(UserWarning):
    """Something worth knowing that does not stop the computation."""
