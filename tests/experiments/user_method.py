"""User catch methods named by import path in the campaign tests (``user_method:Lucky``,
``user_method:PaperPlane``)."""

from __future__ import annotations

from quadcatch.catching.selection import PlaneIntersection


class Lucky:
    """For the test double (``fake_episode``), which reads ``success_probability``."""

    success_probability = 1.0


class PaperPlane(PlaneIntersection):
    """A user method for the real episode: the paper's plane intersection at x = 0.20 m
    (the built-in uses 0.25 m), with the no-argument constructor user classes need."""

    def __init__(self) -> None:
        super().__init__(x_offset_m=0.20)
