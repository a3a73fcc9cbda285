"""What the package imports is what pyproject.toml declares, and the lock file pins all of it:
a module-level import of the package needs a runtime dependency, a lazy one (inside a function)
at least an extra, and the tests, benchmarks and scripts the dev extra; constraints/lock.txt
(``make lock``) pins every declared requirement at a version its specifier allows."""

from __future__ import annotations

import ast
import functools
import re
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest
from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[1]
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
# modules of the repository itself that tests, benchmarks and scripts import from beside them
LOCAL = {p.stem for d in ("tests", "benchmarks", "scripts") for p in (ROOT / d).rglob("*.py")}


packages_distributions = functools.cache(metadata.packages_distributions)


def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _declared(group: str | None) -> set[str]:
    reqs = PROJECT["dependencies"] if group is None else PROJECT["optional-dependencies"][group]
    return {_norm(Requirement(r).name) for r in reqs}


RUNTIME = _declared(None)
EXTRAS = set().union(*(_declared(g) for g in PROJECT["optional-dependencies"]))
DEV = RUNTIME | _declared("dev")
#: subpackages that are an extra as a whole: never imported by the rest of the package, their own
#: ``__init__`` says which extra to install when its import fails
OPTIONAL_PACKAGES = {"envs": _declared("gym")}


def _imports(path: Path) -> list[tuple[str, bool]]:
    """(top-level module, imported at module level) of every absolute import in ``path``."""
    tree = ast.parse(path.read_text(), str(path))
    top = {id(n) for n in tree.body}
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        out += [(n.split(".")[0], id(node) in top) for n in names]
    return out


def _third_party(paths: list[Path]) -> dict[tuple[str, bool], list[str]]:
    dists = packages_distributions()
    found: dict[tuple[str, bool], list[str]] = {}
    for path in paths:
        for mod, module_level in _imports(path):
            if mod in sys.stdlib_module_names or mod in {"quadcatch", "__future__"} | LOCAL:
                continue
            key = (mod, module_level)
            found.setdefault(key, []).append(str(path.relative_to(ROOT)))
    missing = sorted({m for m, _ in found if m not in dists})
    assert not missing, f"imported but not installed, so not checked: {missing}"
    return found


def test_every_import_of_the_package_is_declared_where_it_is_needed():
    dists = packages_distributions()
    bad = []
    for (mod, module_level), where in _third_party(sorted((ROOT / "src").rglob("*.py"))).items():
        names = {_norm(d) for d in dists[mod]}
        need = RUNTIME if module_level else RUNTIME | EXTRAS
        sub = Path(where[0]).parts[2] if len(Path(where[0]).parts) > 3 else ""
        if module_level and all(Path(w).parts[2:3] == (sub,) for w in where):
            need = need | OPTIONAL_PACKAGES.get(sub, set())
        if not names & need:
            what = "runtime dependencies" if module_level else "dependencies or extras"
            bad.append(f"{mod} ({'/'.join(sorted(names))}) not in the {what}: {where[0]}")
    assert not bad, "\n".join(bad)


def test_every_import_of_the_tests_benchmarks_and_scripts_is_in_the_dev_extra():
    paths = [
        p for d in ("tests", "benchmarks", "scripts") for p in sorted((ROOT / d).rglob("*.py"))
    ]
    dists = packages_distributions()
    bad = [
        f"{mod} ({'/'.join(dists[mod])}) not in the runtime or dev dependencies: {where[0]}"
        for (mod, _), where in _third_party(paths).items()
        if not {_norm(d) for d in dists[mod]} & DEV
    ]
    assert not bad, "\n".join(bad)


def _lock() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "constraints" / "lock.txt").read_text().splitlines():
        line = line.strip()
        if line and not line.startswith("#"):
            name, _, version = line.partition("==")
            assert version, f"constraints/lock.txt: not a name==version pin: {line!r}"
            pins[_norm(name)] = version
    return pins


@pytest.mark.parametrize(
    "group", [None, *sorted(PROJECT["optional-dependencies"])], ids=lambda g: g or "runtime"
)
def test_the_lock_pins_every_requirement_within_its_specifier(group):
    pins = _lock()
    reqs = PROJECT["dependencies"] if group is None else PROJECT["optional-dependencies"][group]
    for text in reqs:
        req = Requirement(text)
        name = _norm(req.name)
        assert name in pins, f"{name} is not in constraints/lock.txt: run make lock"
        assert req.specifier.contains(pins[name], prereleases=True), (
            f"constraints/lock.txt pins {name}=={pins[name]}, outside {text!r}: run make lock"
        )
    assert "quadcatch" not in pins and {"pip", "setuptools", "wheel"} <= set(pins)
