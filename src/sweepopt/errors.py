"""The exception hierarchy: one root, kinds a caller can tell apart.

Every error a user can cause derives from :class:`SweepoptError`.  The CLI turns
any of them into one line on stderr and exit code 2; the library never prints.
"""

from __future__ import annotations

__all__ = [
    "SweepoptError",
    "InstanceError",
    "MapFormatError",
    "UnknownOptionError",
    "PlanFormatError",
    "NoPathError",
    "RoutingError",
    "InfeasibleError",
    "TooFewRobotsError",
    "SolverError",
    "ModelError",
    "ResultFormatError",
    "RegistrationError",
    "BatchError",
]


class SweepoptError(Exception):
    """Root of every error that sweepopt raises on purpose."""


class InstanceError(SweepoptError, ValueError):
    """An instance, map, sensor or option that cannot be used as given."""


class MapFormatError(InstanceError):
    """A map file that cannot be read: ragged rows, unknown characters, missing header."""


class UnknownOptionError(InstanceError, KeyError):
    """A registry key (method, variant, backend, ...) that does not exist.

    The message lists the valid keys.
    """

    def __str__(self) -> str:  # KeyError would repr() the message
        return str(self.args[0]) if self.args else ""


class PlanFormatError(SweepoptError, ValueError):
    """A plan file that is not a valid ``sweepopt.plan/1`` document."""


class ResultFormatError(PlanFormatError):
    """A report or solver result that is not valid (a bad field in a plan file, or built wrong)."""


class NoPathError(SweepoptError):
    """No path exists between two cells (or none within the search horizon)."""


class RoutingError(NoPathError):
    """Cooperative A* could not route a team: every cell is reachable, but the robots block each other
    (a planning failure, not a mistake in the input)."""


class InfeasibleError(SweepoptError):
    """The request has no solution (for example a model proven infeasible)."""


class TooFewRobotsError(InfeasibleError):
    """The team is too small for the terrain (names the row or component that needs more)."""


class SolverError(SweepoptError):
    """The solver failed or is not available."""


class ModelError(SweepoptError, ValueError):
    """A linear model built with bad arguments (shapes, bounds, senses, column references)."""


class RegistrationError(SweepoptError, ValueError):
    """A registry entry added twice (a method, loader or checker name must be unique)."""


class BatchError(SweepoptError):
    """A batch that cannot run or be resumed: a results table that is not a bench table, an output
    that cannot be written, a Dask scheduler that does not answer, a worker process that cannot start."""
