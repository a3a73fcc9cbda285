"""Numbers checked where they enter, in SI units, with the likely unit mistake named (issue 30):
milliseconds typed for seconds, millimetres for metres — on the command line, in a TOML
table, in a track file, in an API call — and bounds that admit every value a study uses."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from quadcatch.catching.settings import parse_t_thresh
from quadcatch.catching.track import parse_track, read_track
from quadcatch.cli.main import main
from quadcatch.config import milli_hint, nonfinite_entries, require_point_near
from quadcatch.errors import ConfigError, DataError
from quadcatch.experiments.campaign import CampaignConfig
from quadcatch.experiments.studies import SWEEPS
from quadcatch.robot.aim import check_aim
from quadcatch.sim.episode_config import EpisodeConfig

ROOT = Path(__file__).resolve().parents[1]


def test_milli_hint_names_the_thousandth_only_where_it_fits() -> None:
    assert milli_hint(21, 0.0, 1.0, "s") == " — did you mean 0.021 s (21 ms)?"
    assert milli_hint(215, -1.0, 1.0, "m") == " — did you mean 0.215 m (215 mm)?"
    assert milli_hint(0.5, 0.0, 1.0, "s") == ""  # inside: no mistake
    assert milli_hint(5000, 0.0, 1.0, "s") == ""  # 5 s is still too long: not a unit mistake
    assert milli_hint(21, 0.0, 1.0, "°") == ""  # degrees have no milli-unit people type
    assert milli_hint(math.nan, 0.0, 1.0, "s") == ""


@pytest.mark.parametrize(
    "settings, said",
    [
        ({"t_thresh_s": 21.0}, "did you mean 0.021 s (21 ms)?"),
        ({"actuator_delay_s": 20.0}, "did you mean 0.02 s (20 ms)?"),
        ({"camera_latency_s": 80.0}, "did you mean 0.08 s (80 ms)?"),
        ({"flight_time_s": 1e-9}, "flight_time_s must be in 0.1 … 3 s"),
        ({"flight_time_s": 450.0}, "did you mean 0.45 s (450 ms)?"),
        ({"release_distance_m": 2000.0}, "did you mean 2 m (2000 mm)?"),
        ({"processing_time_s": 30.0}, "did you mean 0.03 s (30 ms)?"),
        ({"aim": "215,0,-67"}, "did you mean 0.215,0,-0.067 m (215,0,-67 mm)?"),
        ({"max_time_s": 4000.0}, "max_time_s must be ≤ 60 s"),
        ({"camera_tilt_error_deg": 90.0}, "camera_tilt_error_deg must be in -45 … 45°"),
        ({"spin_sigma_rev_s": 1e6}, "spin_sigma_rev_s must be in [0, 20] rev/s per axis"),
        ({"backspin_rev_s": 500.0}, "backspin_rev_s must be finite and within ±20 rev/s"),
        ({"sim_dt_s": 0.0004}, "control_dt_s / sim_dt_s must be a positive integer"),
        ({"faults": {"stall_at_s": 1e9}}, "faults.stall_at_s must be ≤ 60 s"),
    ],
)
def test_an_episode_setting_out_of_bounds_is_named_with_the_unit_mistake(
    settings: dict, said: str
) -> None:
    with pytest.raises(ConfigError, match=r"\S") as exc:
        EpisodeConfig(**settings)
    assert said in str(exc.value)


def test_every_value_a_study_sweeps_is_admitted() -> None:
    for sweep in SWEEPS.values():
        for v in {*sweep.values, *sweep.quick_values}:
            EpisodeConfig(**{sweep.setting: v})  # raises if a bound excluded a study's value
    assert max(SWEEPS["sweep-actuator"].values) == 0.02  # the delay sweep to 20 ms


def test_t_thresh_presets_and_bounds() -> None:
    assert parse_t_thresh("published") == 0.15 and parse_t_thresh("0.021") == 0.021
    with pytest.raises(ConfigError, match=r"got 21.0 s — did you mean 0.021 s \(21 ms\)\?"):
        parse_t_thresh("21")


def test_points_near_the_robot_and_the_aim() -> None:
    require_point_near("--center", (0.215, 0.0, -0.067), 1.0, "reach")
    with pytest.raises(ConfigError, match=r"--center 215,0,-67 lies 225 m .* did you mean"):
        require_point_near("--center", (215, 0, -67), 1.0, "reach")
    check_aim("low")
    check_aim("0.25,0,0.1")
    for bad in ("100,0,0", "1,2", "1,x,3", "0,0,nan"):
        with pytest.raises(ConfigError, match="aim"):
            check_aim(bad)


def test_a_campaign_names_a_non_finite_toml_key_and_refuses_a_far_aim_before_its_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert nonfinite_entries({"a": 1.0, "faults": {"jitter_s": math.inf}}) == [
        ("faults.jitter_s", math.inf)
    ]
    with pytest.raises(ConfigError, match=r"\[episode\] actuator_delay_s = nan"):
        CampaignConfig(episode={"actuator_delay_s": math.nan})
    toml = tmp_path / "c.toml"
    toml.write_text("[episode]\nactuator_delay_s = nan\n")
    out = tmp_path / "c"
    assert main(["campaign", "--config", str(toml), "--out", str(out)]) == 2
    assert "[episode] actuator_delay_s = nan: must be a finite number" in capsys.readouterr().err
    assert main(["campaign", "--aim", "100,0,0", "--out", str(out), "--throws", "1"]) == 2
    assert "aim 100,0,0 lies 100 m" in capsys.readouterr().err
    assert not out.exists()  # nothing made: no folder, manifest, results or lock


@pytest.mark.parametrize(
    "scale_t, scale_p, said",
    [
        (1.0, 1000.0, "are they in millimetres? x,y,z are metres in C: divide them by 1000"),
        (1000.0, 1.0, "are the times in milliseconds? t is in seconds: divide it by 1000"),
    ],
)
def test_a_track_in_millimetres_or_milliseconds_is_refused_with_the_fix(
    tmp_path: Path, scale_t: float, scale_p: float, said: str
) -> None:
    rows = read_track(ROOT / "data" / "sample_track.csv")
    lines = ["t,x,y,z"] + [
        f"{t * scale_t:.6f},{p[0] * scale_p:.6f},{p[1] * scale_p:.6f},{p[2] * scale_p:.6f}"
        for t, p in zip(rows.t_s, rows.p_C_m, strict=True)
    ]
    path = tmp_path / "track.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(DataError, match="track.csv") as exc:
        read_track(path)
    assert said in str(exc.value)


def test_one_absurd_row_is_an_outlier_not_a_unit_mistake() -> None:
    """A single row far away is left to the predictor's gate (it is refused there with its
    reason); only a track that is wrong as a whole is refused when read."""
    text = (ROOT / "data" / "sample_track.csv").read_text().splitlines()
    i = next(k for k, line in enumerate(text) if line and line[0].isdigit()) + 4
    t = text[i].split(",")[0]
    text[i] = f"{t},1e200,0,0.5"
    assert len(parse_track("\n".join(text))) == 13


@pytest.mark.parametrize(
    "argv, said",
    [
        (["catch", "--t-thresh", "21"], "argument --t-thresh: t_thresh_s must be ≤ 1 s"),
        (["sim", "throw", "--flight-time", "1e-9"], "argument --flight-time: must be ≥ 0.1 s"),
        (["catch", "--latency", "80"], "did you mean 0.08 s (80 ms)?"),
        (["predict", "--method", "plane", "--x-offset", "250"], "did you mean 0.25 m (250 mm)?"),
        (["predict", "--method", "min-distance", "--center", "215,0,-67"], "did you mean 0.215"),
        (["demos", "collect", "--preference", "50"], "did you mean 0.05 m (50 mm)?"),
        (["tune", "t-thresh", "--values", "21,30"], "did you mean 0.021 s (21 ms)?"),
    ],
)
def test_the_command_line_names_the_unit_mistake(
    argv: list[str], said: str, capsys: pytest.CaptureFixture[str]
) -> None:
    if argv[0] == "predict":
        argv = [*argv, str(ROOT / "data" / "sample_track.csv")]
    assert main(argv) == 2
    assert said in capsys.readouterr().err


def test_a_camera_mount_in_millimetres_is_named(tmp_path: Path) -> None:
    from quadcatch.hardware.calibration import CameraMount

    cal = tmp_path / "cal.toml"
    cal.write_text("[mount]\ntilt_deg = 10.0\nposition_C_m = [50, 0, 300]\n")
    with pytest.raises(ConfigError, match=r"did you mean 0\.05,0,0\.3 m \(50,0,300 mm\)\?"):
        CameraMount.from_toml(cal)
    cal.write_text("[mount]\ntilt_deg = 10.0\nposition_C_m = [0.05, 0, 0.3]\n")
    assert CameraMount.from_toml(cal).position_C_m == (0.05, 0.0, 0.3)
