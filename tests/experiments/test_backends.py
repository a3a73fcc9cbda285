"""The campaign backends' configuration and errors (the Ray runs: tests/integration)."""

from __future__ import annotations

import sys
from typing import Any

import pytest

from quadcatch.errors import ConfigError, HardwareError
from quadcatch.experiments.backends import BackendConfig, RayExecutor, open_executor
from quadcatch.provenance import host_info


# --- configuration ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"backend": "slurm"}, "backend must be one of local, ray"),
        ({"workers": 0}, "workers must be ≥ 1"),
        ({"workers": True}, "workers must be an integer"),
        ({"ray_address": "auto"}, "--ray-address needs --backend ray"),
        ({"backend": "ray", "ray_address": " "}, "must not be empty"),
    ],
)
def test_backend_config_refuses(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        BackendConfig(**kwargs)


def test_backend_config_describes_itself() -> None:
    assert BackendConfig().describe() == "1 local worker(s)"
    assert BackendConfig("ray", 2).describe() == "ray (2 CPUs here)"
    assert BackendConfig("ray", 1, "auto").describe() == "ray (auto)"
    assert not BackendConfig().parallel and BackendConfig("ray").parallel


def test_one_local_worker_runs_in_process() -> None:
    assert open_executor(BackendConfig("local", 1)) is None


def test_ray_missing_is_a_clear_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(HardwareError, match=r'pip install "quadcatch\[cluster\]"'):
        RayExecutor(num_cpus=1)


def test_host_info_names_cpu_and_versions() -> None:
    h = host_info()
    assert h["cpu"] and h["cores"] >= 1
    assert {"python", "numpy", "mujoco", "quadcatch"} <= set(h["versions"])


def test_installed_versions_list_every_distribution() -> None:
    from quadcatch.provenance import installed_versions

    v = installed_versions()
    assert v["numpy"] and v["mujoco"] and v["quadcatch"]
    assert list(v) == sorted(v)
