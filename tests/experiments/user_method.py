"""A user catch method named by import path in the campaign tests (``user_method:Lucky``)."""

from __future__ import annotations


class Lucky:
    """Used with the test double: it reads ``success_probability``."""

    success_probability = 1.0
