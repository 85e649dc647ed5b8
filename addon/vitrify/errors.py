"""The one vocabulary of invalid input.

Every error that means "the input is wrong, change it" derives from ``InputError``:
a spec key, a command-line option, a file that is not what it should be. Its message
names the field or file and what is allowed. The command line maps it to exit status
2 (``cli.main``), the Blender operators report it as invalid input
(``blender.session.report_error``); any other exception is a failure of Vitrify
itself (exit status 1).
"""

from __future__ import annotations


class InputError(ValueError):
    """Invalid input; the message names the field or file and what is allowed."""
