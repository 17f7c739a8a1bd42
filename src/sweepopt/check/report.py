"""What the checker found: validity, metrics and violations, as plain data (the shared result types)."""

from __future__ import annotations

from ..results import Report, Violation

__all__ = ["Report", "Violation"]
