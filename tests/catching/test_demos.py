"""Demonstrations: the operator's stated policy, the CSV, the fit with BIC, coverage, Fig. 6."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from quadcatch.catching.demos import (
    CSV_COLUMNS,
    Demo,
    DemoOperator,
    OperatorPolicy,
    coverage,
    demo_seed,
    draw_aim,
    fit_demos,
    plot_fig6,
    read_csv,
    write_csv,
)
from quadcatch.catching.tuning import best_t_thresh, check_objects, parse_values
from quadcatch.errors import ConfigError, DataError
from quadcatch.perception.measurement import Measurement
from quadcatch.robot.workspace import CatchFrame, Workspace


@pytest.fixture(scope="module")
def ws() -> Workspace:
    return Workspace(CatchFrame.from_kneel_keyframe())


def _path(ws: Workspace, y: float = 0.0):
    """A straight line through the workspace along −x at the nominal centre's height."""
    ts = np.arange(0.0, 0.6, 0.001) + 0.5
    x = 1.5 - 3.0 * (ts - 0.5)
    c = ws.nominal_center_C
    ps = np.stack([x, np.full_like(x, c[1] + y), np.full_like(x, c[2])], axis=1)
    return ts, ps


def test_operator_picks_a_reachable_point_on_the_true_path(ws):
    plan = SimpleNamespace(release_t_s=0.5)
    ts, ps = _path(ws)
    op = DemoOperator(OperatorPolicy(), np.random.default_rng(0))
    op.start(plan, (ts, ps), ws)
    assert op.pick_C_m is not None and op.pick_t_s is not None
    assert ws.reachable(op.pick_C_m, True)
    i = int(np.argmin(np.abs(ts - op.pick_t_s)))
    assert np.allclose(ps[i], op.pick_C_m)
    assert op.pick_t_s >= 0.5 + op.policy.reaction_s + op.policy.min_lead_s
    # before the decision: no target; after: the pick
    m = Measurement.rejected(0.55, 0.6, "no_depth")
    assert op.process(m, 0.55).target_position_C_m is None
    out = op.process(m, 0.7)
    assert np.array_equal(out.target_position_C_m, op.pick_C_m) and out.target_t_s == op.pick_t_s


def test_operator_preference_concentrates_on_the_centre(ws):
    plan = SimpleNamespace(release_t_s=0.5)
    ts, ps = _path(ws)
    c = ws.nominal_center_C
    picks = {}
    for sigma in (0.005, 0.2):
        d = []
        for s in range(40):
            op = DemoOperator(OperatorPolicy(preference_m=sigma), np.random.default_rng(s))
            op.start(plan, (ts, ps), ws)
            d.append(np.linalg.norm(op.pick_C_m - c))
        picks[sigma] = np.asarray(d)
    assert np.max(picks[0.005]) < 0.02  # a sharp preference (4 σ): always near the centre
    assert np.mean(picks[0.2]) > 3 * np.mean(picks[0.005])  # a loose one: spread out


def test_operator_declines_a_throw_out_of_reach(ws):
    plan = SimpleNamespace(release_t_s=0.5)
    ts, ps = _path(ws, y=1.0)  # a metre to the side
    op = DemoOperator(OperatorPolicy(), np.random.default_rng(0))
    op.start(plan, (ts, ps), ws)
    assert op.pick_C_m is None
    assert op.process(Measurement.rejected(0.9, 0.9, "x"), 0.9).target_reason == "never_in_reach"


def test_aims_are_inside_the_closed_workspace(ws):
    rng = np.random.default_rng(0)
    aims = np.array([draw_aim(ws, rng) for _ in range(50)])
    assert all(ws.reachable(a, True) for a in aims)
    assert np.ptp(aims[:, 1]) > 0.1 and np.ptp(aims[:, 2]) > 0.2  # spread over the workspace


def test_demo_seeds_are_deterministic_and_distinct():
    a, ra = demo_seed(3, 0)
    b, rb = demo_seed(3, 0)
    c, _ = demo_seed(3, 1)
    assert a == b and a != c and ra.random() == rb.random()


def test_csv_round_trip(tmp_path):
    demos = [Demo(i, 10 + i, "ABC"[i % 3], (0.25, 0.0, -0.05), (0.24, 0.01, -0.06),
                  (0.2 + 0.01 * i, 0.001 * i, -0.07), (0.14, 0.0, -0.2 - 0.01 * i))
             for i in range(5)]  # fmt: skip
    p = write_csv(demos, tmp_path / "d.csv")
    pts, names = read_csv(p)
    assert pts.shape == (5, 3) and names == ["A", "B", "C", "A", "B"]
    assert pts[3, 0] == 0.2 + 0.01 * 3
    final, _ = read_csv(p, position="final")
    assert final[3, 2] == -0.2 - 0.01 * 3
    with pytest.raises(ConfigError, match="position"):
        read_csv(p, position="middle")


@pytest.mark.parametrize(
    "text, msg",
    [
        ("a,b,c\n", "header"),
        (",".join(CSV_COLUMNS) + "\n1,2,A,0,0,0,0,0,0,x,0,0,0,0,0\n", "numbers"),
        (",".join(CSV_COLUMNS) + "\n1,2,A,0,0\n", "columns"),
        (",".join(CSV_COLUMNS) + "\n", "no demonstrations"),
    ],
)
def test_bad_csv_is_refused(tmp_path, text, msg):
    p = tmp_path / "bad.csv"
    p.write_text(text, encoding="utf-8")
    with pytest.raises(DataError, match=msg):
        read_csv(p)
    with pytest.raises(DataError, match="does not exist"):
        read_csv(tmp_path / "none.csv")


def test_fit_picks_k_by_bic_and_reports_coverage(ws, tmp_path):
    rng = np.random.default_rng(0)
    c = ws.nominal_center_C
    one = c + rng.normal(0, 0.03, (120, 3))
    rep = fit_demos(one, k_max=3, seed=0, workspace=ws)
    assert rep.selected_k == 1 and len(rep.bic) == 3
    assert rep.bic[0]["bic"] == min(r["bic"] for r in rep.bic)
    assert 0.0 < rep.coverage["fraction_within_radius"] < 1.0
    two = np.vstack([c + rng.normal(0, 0.01, (80, 3)),
                     c + np.array([0.0, 0.15, 0.15]) + rng.normal(0, 0.01, (80, 3))])  # fmt: skip
    assert fit_demos(two, k_max=3, seed=0).selected_k == 2
    wide = coverage(c + rng.uniform(-0.2, 0.2, (400, 3)), ws)
    assert wide["fraction_within_radius"] > rep.coverage["fraction_within_radius"]
    png = tmp_path / "fig6.png"
    plot_fig6(rep.gmm, one, png, ws)
    assert png.stat().st_size > 10_000


def test_tuning_helpers():
    assert parse_values("0.05:0.08:0.01") == [0.05, 0.06, 0.07, 0.08]
    assert parse_values("0.1,0.12") == [0.1, 0.12]
    with pytest.raises(ConfigError):
        parse_values("0.1:x")
    with pytest.raises(ConfigError, match="test object"):
        check_objects(["A", "D"])
    from quadcatch.catching.tuning import SweepRow

    def row(t, k, n=20):
        from quadcatch.catching.tuning import wilson

        return SweepRow(t, n, k, k / n, wilson(k, n), {}, {})

    assert best_t_thresh([row(0.08, 5), row(0.1, 12), row(0.12, 9)]) == 0.1
    # a tied plateau → its middle
    assert best_t_thresh([row(0.08, 12), row(0.1, 12), row(0.12, 12), row(0.14, 3)]) == 0.1
