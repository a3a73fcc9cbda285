"""The one prediction plot: the chosen catch point marked and the catch plane labelled in the
side, top and front views; ``quadcatch predict --plot`` and the demo's plot both draw it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from quadcatch.cli.main import main
from quadcatch.conventions import X_OFFSET_M
from quadcatch.experiments import figures

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "data" / "sample_track.csv"


@pytest.fixture
def kept_figures(monkeypatch):
    """The figures the plot closes, kept open for inspection."""
    import matplotlib.pyplot as plt

    kept = []
    monkeypatch.setattr(plt, "close", lambda fig=None: kept.append(fig))
    yield kept
    for fig in kept:
        plt.figure(fig.number)
        plt.clf()


def _legend(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()] if ax.get_legend() else []


def test_the_plot_marks_the_catch_point_and_labels_the_plane(tmp_path, kept_figures):
    t = np.arange(8) * 0.033
    p = np.stack([2.0 - 4.0 * t, 0.02 + 0.0 * t, 0.1 + 2.0 * t - 4.905 * t**2], axis=1)

    def ballistic(ts):
        return np.stack([2.0 - 4.0 * ts, 0.02 + 0.0 * ts, 0.1 + 2.0 * ts - 4.905 * ts**2], 1)

    used = np.ones(8, bool)
    used[5] = False
    out = figures.plot_prediction(
        tmp_path / "p.png", t, p, ballistic, ballistic, used=used, x_offset_m=0.215,
        catch_point_C_m=(0.215, 0.02, -0.05), catch_label="catch point (plane)",
    )  # fmt: skip
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [f.name for f in tmp_path.iterdir()] == ["p.png"]  # written atomically
    (fig,) = kept_figures
    side = fig.axes[0]
    assert [a.get_title() for a in fig.axes] == [v[2] for v in figures.PREDICTION_VIEWS]
    legend = _legend(side)
    assert "catch plane x = 0.215 m (plane method)" in legend and "catch point (plane)" in legend
    assert "observations (not used)" in legend
    assert any("catch plane" in t.get_text() for t in side.texts)  # the plane's own label
    for ax, (i, j, _) in zip(fig.axes, figures.PREDICTION_VIEWS, strict=True):
        stars = [ln for ln in ax.get_lines() if ln.get_marker() == "*"]
        assert len(stars) == 1
        x, y = stars[0].get_data()
        assert (x[0], y[0]) == pytest.approx(((0.215, 0.02, -0.05)[i], (0.215, 0.02, -0.05)[j]))


def test_predict_and_the_demo_draw_the_same_plot(tmp_path, monkeypatch, capsys):
    calls = []
    real = figures.plot_prediction

    def spy(path, *a, **k):
        calls.append(k)
        return real(path, *a, **k)

    monkeypatch.setattr(figures, "plot_prediction", spy)
    argv = ["predict", str(SAMPLE), "--method", "plane", "--plot", str(tmp_path / "a.png")]
    assert main(argv) == 0
    capsys.readouterr()
    from quadcatch.experiments.paper_figures import plot_episode_prediction
    from quadcatch.sim.episode import EpisodeConfig, run_episode

    log = tmp_path / "ep.jsonl"
    r = run_episode(EpisodeConfig(method="plane"), 1, log_path=str(log), log_ticks=False)
    plot_episode_prediction(log, [], [], tmp_path / "b.png", t_end_s=r.t_arrival_s)
    predict_call, demo_call = calls
    for k in (predict_call, demo_call):
        assert k["x_offset_m"] == pytest.approx(X_OFFSET_M)
        assert k["catch_point_C_m"] is not None and "catch point" in k["catch_label"]
    if r.t_close_s is not None:  # the demo marks the point the feet closed on
        assert demo_call["catch_point_C_m"] == pytest.approx(r.target_at_close_C_m)
