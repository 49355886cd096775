"""Errors a user can cause; the command line prints them as one line and exits non-zero."""

from __future__ import annotations


class AcvfError(Exception):
    """Base class of every error that is the user's input, not a bug in the toolkit.

    Catch it to handle every user error at once; the command line prints its message as one line.

    Parameters
    ----------
    *args
        The message (one line), as for :class:`Exception`.

    Examples
    --------
    >>> try:
    ...     raise ParameterError("gain k = -1 must be positive")
    ... except AcvfError as error:
    ...     print(f"{type(error).__name__}: {error}")
    ParameterError: gain k = -1 must be positive
    """


class PathSyntaxError(AcvfError, ValueError):
    """Path text that the safe path language refuses (names the token and its column).

    Parameters
    ----------
    *args
        The message (one line), as for :class:`Exception`.

    Examples
    --------
    >>> from acvf_design.paths.parse import parse_path
    >>> try:
    ...     parse_path("x + __import__('os')")
    ... except PathSyntaxError as error:
    ...     print(isinstance(error, ValueError), str(error).split(":")[0])
    True unknown function '__import__' at column 5
    """


class PathDomainError(AcvfError, ValueError):
    """A path evaluated where it is undefined or not finite (names the position).

    Parameters
    ----------
    *args
        The message (one line), as for :class:`Exception`.

    Examples
    --------
    >>> try:
    ...     raise PathDomainError("the path y - sqrt(x) is undefined at x = -1 m")
    ... except ValueError as error:
    ...     print(error)
    the path y - sqrt(x) is undefined at x = -1 m
    """


class ParameterError(AcvfError, ValueError):
    """A gain, speed, duration or other parameter outside its valid range.

    Parameters
    ----------
    *args
        The message (one line), as for :class:`Exception`.

    Examples
    --------
    >>> try:
    ...     raise ParameterError("duration -1 s must be positive")
    ... except AcvfError as error:
    ...     print(error)
    duration -1 s must be positive
    """


class InfeasibleError(AcvfError):
    """A request that has no solution (for example an optimal-control problem IPOPT cannot satisfy).

    Parameters
    ----------
    *args
        The message (one line), as for :class:`Exception`.

    Examples
    --------
    >>> try:
    ...     raise InfeasibleError("no trajectory reaches the path within 10 s")
    ... except AcvfError as error:
    ...     print(isinstance(error, ValueError), error)
    False no trajectory reaches the path within 10 s
    """


class ConfigError(AcvfError, ValueError):
    """A malformed study or sweep configuration (names the key and line).

    Parameters
    ----------
    *args
        The message (one line), as for :class:`Exception`.

    Examples
    --------
    >>> try:
    ...     raise ConfigError("study.toml line 3: unknown key 'gian'")
    ... except AcvfError as error:
    ...     print(error)
    study.toml line 3: unknown key 'gian'
    """


__all__ = ["AcvfError", "ConfigError", "InfeasibleError", "ParameterError", "PathDomainError", "PathSyntaxError"]
