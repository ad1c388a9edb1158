"""Errors a user can cause. The CLI prints them as one line and exits non-zero."""


class UvrpError(ValueError):
    """Bad input: the message names the field or mission at fault."""


class ProblemError(UvrpError):
    """The problem data is malformed or infeasible."""


class SolutionError(UvrpError):
    """A solution does not fit its problem (a mission missing or twice, a wrong group, ...)."""
