"""``--viewer``: without a display a one-line error and exit 2 before any work; the pacing to
simulated time, and the passive viewer's syncing, on a stand-in clock and viewer."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from quadcatch.cli._viewer import Pacer, PassiveViewer
from quadcatch.cli.main import main


@pytest.mark.parametrize(
    "argv",
    [
        ["catch", "--viewer"],
        ["sim", "throw", "--viewer"],
        ["sim", "hold", "--viewer"],
        ["standup", "--viewer"],
        ["demo", "--viewer", "--no-standup", "--perception", "oracle"],
    ],
)
def test_without_a_display_the_viewer_is_one_line_and_exit_2(argv, capsys, monkeypatch, tmp_path):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if argv[0] == "demo":
        argv = [*argv, "--out", str(tmp_path / "demo")]
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "--viewer needs a display" in lines[0]
    assert not (tmp_path / "demo").exists()


class FakeClock:
    def __init__(self):
        self.t = 100.0
        self.slept = []

    def __call__(self):
        return self.t

    def sleep(self, s):
        self.slept.append(s)
        self.t += s


def test_the_pacer_syncs_60_times_a_simulated_second_and_waits_for_the_wall_clock():
    clock = FakeClock()
    pacer = Pacer(60.0, clock=clock, sleep=clock.sleep)
    syncs = 0
    for k in range(1001):  # 1 s of 1 kHz ticks, each computed in 0.2 ms of wall time
        t = k * 1e-3
        clock.t += 2e-4
        if pacer.due(t):
            syncs += 1
            pacer.wait(t)
    assert syncs == 60 or syncs == 61
    # the wall clock has followed the simulated second (within one sync period)
    assert clock.t - 100.0 == pytest.approx(1.0, abs=1.0 / 60 + 1e-3)
    assert all(s > 0 for s in clock.slept)


def test_the_pacer_does_not_race_after_a_slow_stretch_nor_after_a_reset():
    clock = FakeClock()
    pacer = Pacer(60.0, max_behind_s=0.1, clock=clock, sleep=clock.sleep)
    assert pacer.due(0.0) and pacer.wait(0.0) == 0.0
    clock.t += 2.0  # the simulation spent 2 s of wall time on 0.1 s simulated
    assert pacer.due(0.1) and pacer.wait(0.1) == 0.0  # far behind: re-anchored here
    clock.t += 0.001
    assert pacer.due(0.2)
    assert pacer.wait(0.2) == pytest.approx(0.099)  # paced again from the new anchor
    # time goes back (a reset): paced from the new start, not after the old schedule
    assert pacer.due(0.0)
    assert pacer.wait(0.0) == 0.0
    assert not pacer.due(0.005)


def test_the_passive_viewer_opens_once_per_model_syncs_when_due_and_stops_when_closed():
    launched = []

    class Handle:
        def __init__(self):
            self.syncs, self.running, self.closed = 0, True, False

        def sync(self):
            self.syncs += 1

        def is_running(self):
            return self.running

        def close(self):
            self.closed = True

    def launch(model, data):
        launched.append(Handle())
        return launched[-1]

    clock = FakeClock()
    viewer = PassiveViewer(Pacer(50.0, clock=clock, sleep=clock.sleep), launch=launch)
    world = SimpleNamespace(model=object(), data=object(), t_s=0.0)
    for k in range(100):
        world.t_s = k * 1e-3
        viewer.on_tick(world, None)
    assert len(launched) == 1 and launched[0].syncs == 5  # 0, 20, 40, 60, 80 ms
    launched[0].running = False  # the user closed the window
    for k in range(100, 200):
        world.t_s = k * 1e-3
        viewer(world)
    assert launched[0].syncs == 5
    world.model = object()  # another model: the viewer reopens on it
    viewer.standup_tick(world)
    assert len(launched) == 2 and launched[0].closed
    viewer.close()
    assert launched[1].closed


def test_each_tick_is_none_the_one_callback_or_both_in_order():
    from quadcatch.cli._viewer import each_tick

    calls: list[tuple[str, object]] = []

    def video(w: object) -> None:
        calls.append(("video", w))

    def viewer(w: object) -> None:
        calls.append(("viewer", w))

    assert each_tick(None, None) is None
    assert each_tick(video, None) is video and each_tick(None, viewer) is viewer
    both = each_tick(video, viewer)
    assert both is not None
    both("world")
    assert calls == [("video", "world"), ("viewer", "world")]
