"""MuJoCo's interactive viewer needs a display: say so in one line before any work."""

from __future__ import annotations

import os

from quadcatch.errors import InputError


def require_display(option: str) -> None:
    """Raise :class:`InputError` (exit 2) unless a display (X11 or Wayland) is available."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError(
            f"{option} needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set; run it on "
            "a desktop (or over ssh -X), or write a video with --video FILE instead"
        )
