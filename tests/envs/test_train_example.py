"""examples/train_sb3.py end to end with a few training steps and one held-out throw."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

pytest.importorskip("gymnasium")
pytest.importorskip("stable_baselines3")

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "train_sb3.py"


def test_train_example_smoke(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = importlib.util.spec_from_file_location("train_sb3", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    out = tmp_path / "sb3"
    summary = module.main(
        ["--timesteps", "16", "--n-steps", "16", "--eval-throws", "1", "--out", str(out)]
    )
    assert (out / "model.zip").is_file()
    saved = json.loads((out / "eval.json").read_text(encoding="utf-8"))
    assert saved["eval"]["n"] == 1 == summary["eval"]["n"]
    assert saved["train"]["timesteps"] >= 16
    text = capsys.readouterr().out
    assert "agent" in text and "scripted" in text and "Wilson 95 %" in text
