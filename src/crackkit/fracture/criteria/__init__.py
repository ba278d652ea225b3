"""Kink criteria (built-in plug-ins registered through ``crackkit_register_criteria``)."""
from __future__ import annotations

from .base import Criterion, critical_load_factor, is_critical

__all__ = ["Criterion", "critical_load_factor", "is_critical"]
