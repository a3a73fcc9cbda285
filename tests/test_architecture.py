"""The layer order (pyproject.toml [tool.importlinter], docs/architecture.md) holds on the tree,
and the check does catch a wrong import (a hardware module importing the simulator)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINT = Path(sys.executable).with_name("lint-imports")


def _lint(src: Path, tmp: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(src)}
    return subprocess.run(
        [str(LINT), "--no-cache", "--config", str(ROOT / "pyproject.toml")],
        capture_output=True,
        text=True,
        cwd=tmp,
        env=env,
        timeout=300,
    )


def test_the_tree_keeps_its_layers(tmp_path: Path) -> None:
    proc = _lint(ROOT / "src", tmp_path)
    assert proc.returncode == 0, proc.stdout[-3000:]
    assert "2 kept, 0 broken" in proc.stdout


def test_a_wrong_import_breaks_the_layers(tmp_path: Path) -> None:
    src = tmp_path / "src"
    shutil.copytree(ROOT / "src" / "quadcatch", src / "quadcatch",
                    ignore=shutil.ignore_patterns("*.onnx", "__pycache__"))  # fmt: skip
    bad = src / "quadcatch" / "hardware" / "calibration.py"
    bad.write_text(
        bad.read_text() + "\n\ndef _oops():\n    from quadcatch.sim.world import World\n"
    )
    proc = _lint(src, tmp_path)
    assert proc.returncode == 1
    assert "quadcatch.hardware.calibration -> quadcatch.sim.world" in proc.stdout


def test_the_closing_threshold_walks_down_the_layers() -> None:
    """``scripts/code_structure.py --walk``: from ``catch --t-thresh`` (and ``run``) to the
    controller's decision in at most 5 modules, and on no path a call from a lower layer back
    into a higher one (the definitions: the script's docstring)."""
    import contextlib
    import io

    from script_loading import load_script

    cs = load_script("code_structure")
    with contextlib.redirect_stderr(io.StringIO()):
        walks = cs.walks()
    for name, w in walks.items():
        assert w["reached"], name
        assert w["climbs"] == [], (name, w["climbs"])
    assert walks["catch"]["n_modules"] <= 5 and walks["run"]["n_modules"] <= 5, walks["catch"]
