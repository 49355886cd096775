"""Errors a user can cause; the command line prints them as one line and exits non-zero."""

from __future__ import annotations


class AcvfError(Exception):
    """Base class of every error that is the user's input, not a bug in the toolkit."""


class PathSyntaxError(AcvfError, ValueError):
    """Path text that the safe path language refuses (names the token and its column)."""


class PathDomainError(AcvfError, ValueError):
    """A path evaluated where it is undefined or not finite (names the position)."""


class ParameterError(AcvfError, ValueError):
    """A gain, speed, duration or other parameter outside its valid range."""


class InfeasibleError(AcvfError):
    """A request that has no solution (for example an optimal-control problem IPOPT cannot satisfy)."""


class ConfigError(AcvfError, ValueError):
    """A malformed study or sweep configuration (names the key and line)."""
