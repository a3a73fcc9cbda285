"""A bit fingerprint of the catch controller: every named preset and configurations with every
optional part on (staged close with touches, glide, matched fall, give-way, hold move and
relaxation, per-axis closed gains, gravity compensation), each driven by the closing rule and by
an external driver, over 600 synthetic 1 kHz ticks (seeded joint noise, a target every 33 ticks).
The SHA-256 of every command, status and timing field per configuration, printed as JSON; a
refactor of the controller must leave every line unchanged.

    OMP_NUM_THREADS=1 .venv/bin/python scripts/controller_fingerprint.py > after.json
    PYTHONPATH=<other checkout>/src .venv/bin/python scripts/controller_fingerprint.py > before.json
"""

from __future__ import annotations

import hashlib
import json
import sys
from collections.abc import Iterator
from dataclasses import replace
from typing import Any

import numpy as np

from quadcatch.catching.controller import CatchController, CatchControllerConfig
from quadcatch.catching.presets import CONTROLLER_PRESETS, controller_config
from quadcatch.sim.world import World

#: one tick of :func:`drive`: the command's and status's arrays, the discrete fields
Tick = tuple[tuple[np.ndarray, ...], tuple[Any, ...]]


def configurations() -> dict[str, CatchControllerConfig]:
    """The presets and three configurations with the optional parts on."""
    cfgs = {n: controller_config(n) for n in CONTROLLER_PRESETS}
    allon = replace(
        controller_config("catch"), follow_s=0.05, follow_distance_max_m=0.03,
        hold_offset_C_m=(0.0, 0.0, 0.05), match_fall_s=0.05, match_fall_after_s=0.03,
        close_duration_s=0.02, closed_center_follow=0.5, kp_closed_n_m=(400.0, 300.0, 500.0),
        kd_closed_n_s_m=(8.0, 6.0, 9.0), gravity_compensation=True,
        closed_offset_C_m=(0.01, 0.0, -0.01),
    )  # fmt: skip
    cfgs["allon"] = allon
    cfgs["allon_thresh"] = replace(
        allon, contact_lead_s=None, stage_clearance_m=None, approach_speed_m_s=None
    )
    cfgs["staged"] = replace(
        allon, stage_clearance_m=0.004, stage_glide_m_s=0.3, stage_glide_end_s=0.01,
        squeeze_after_touch_s=0.005, contact_window_s=0.03, stage_kd_lateral_n_s_m=3.0,
        hold_squeeze_n=8.0, hold_relax_after_s=0.02, hold_relax_ramp_s=0.05, squeeze_depth_m=0.01,
        contact_detect_m=0.002, contact_detect_jump_m_s2=30.0,
    )  # fmt: skip
    cfgs["staged_fallback"] = replace(
        cfgs["staged"], squeeze_after_touch_s=None, stage_glide_m_s=None, match_fall_s=0.0
    )
    return cfgs


def drive(cfg: CatchControllerConfig, world: World, external: bool) -> Iterator[Tick]:
    """600 synthetic ticks of one configuration: per tick the command, the status and the
    controller's discrete fields (seeded joint noise, a target every 33 ticks; with
    ``external`` an external driver's feet and close)."""
    s0 = world.robot.state()
    rng = np.random.default_rng(7)
    ctl = CatchController(cfg, world.workspace, world.kneel_hold_command)
    ctl.reset(s0, world.catch_frame.T_C_trunk)
    t_catch = 0.35
    for k in range(600):
        t = k * 0.001
        q = s0.q_rad + rng.normal(0, 0.02, 12)
        dq = s0.dq_rad_s + rng.normal(0, 0.5, 12)
        st = replace(s0, t_s=t, q_rad=q, dq_rad_s=dq)
        if k % 33 == 0:
            p = np.array([0.25, 0.01, -0.06]) + rng.normal(0, 0.02, 3)
            t_catch += rng.normal(0, 0.003)
            v = np.array([-3.0, 0.1, -2.0]) + rng.normal(0, 0.1, 3)
            ctl.set_target(p, t_catch, v, 0.05 + rng.normal(0, 0.003))
        if external and k % 33 == 5:
            ctl.drive_externally(ctl.feet_around(ctl.center_C_m, 0.08), close=k > 300)
        cmd = ctl.step(st)
        status = ctl.status(t)
        arrays = (cmd.tau_ff_nm, cmd.q_des_rad, cmd.kp_nm_rad, cmd.kd_nms_rad, cmd.dq_des_rad_s,
                  status.center_C_m, *status.feet_des_C_m.values())  # fmt: skip
        fields = (status.closed, status.t_remain_s, ctl.t_close_s, ctl.t_catch_s,
                  ctl.clip_distance_m, ctl.t_touch_s, ctl.t_squeeze_s, ctl.gap_m(t))  # fmt: skip
        yield arrays, fields


def fingerprint(cfg: CatchControllerConfig, world: World, external: bool) -> str:
    """SHA-256 (16 hex digits) of :func:`drive`'s 600 ticks of one configuration."""
    h = hashlib.sha256()
    for arrays, fields in drive(cfg, world, external):
        for a in arrays:
            h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        h.update(repr(fields).encode())
    return h.hexdigest()[:16]


def main() -> None:
    world = World()
    out = {
        f"{name}{'_ext' if ext else ''}": fingerprint(cfg, world, ext)
        for name, cfg in configurations().items()
        for ext in (False, True)
    }
    json.dump(out, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
