"""The package's structure from its syntax trees: the import graph between subpackages (lazy
imports inside functions included), its cycles, the size distributions of modules and functions,
the bare ``Any`` in signatures per package, the function-local imports, the command-line flags
declared in more than one place — and, with ``--walk``, the walk of one parameter from the
command line to the decision that uses it.

    .venv/bin/python scripts/code_structure.py [--json] [--edges] [--root SRC/quadcatch]
    OMP_NUM_THREADS=1 .venv/bin/python scripts/code_structure.py --walk

The layer order the tree keeps is tested by import-linter (``[tool.importlinter]`` in
pyproject.toml, run by ``make test``); this script is the reading aid: it prints every edge
between subpackages with the modules that make it, so a refactor can show the graph before and
after (``--root`` measures another checkout's tree).

Definitions. *Bare Any*: a parameter annotated exactly ``Any`` or a function returning exactly
``Any`` (``dict[str, Any]`` is not bare). *Function-local import*: an ``import``/``from … import``
of a quadcatch module inside a function body (``TYPE_CHECKING`` blocks are module level). *Flag
declaration*: a string literal starting with ``--`` as the first argument of ``add_argument`` or
of the shared option table's ``Option`` in ``cli/``; a flag is duplicated when it has more than
one. *The walk* (``--walk``): the command ``quadcatch catch --t-thresh 0.0437 …`` (and ``run``,
``campaign``, the Gymnasium env) is run under ``sys.setprofile`` until the controller's closing rule
first decides (``ClosingRule.holds``); a call of a quadcatch function is on the walk when the value
0.0437 is one of its arguments — directly (a number, the string ``"0.0437"``, an element of a
mapping or sequence argument) or as a field of an argument object *and* the function's code names
``t_thresh`` — and it hands the value on: returns it, stores it (``self`` holds it on return), or
makes a call on the walk (a check that only reads it, ``require_positive``, is not on it). The
walk's modules are the distinct modules of those calls, in order; a *climb* is a call on the walk
from a function of a lower layer into one of a higher layer (the pyproject's layers), e.g. a
generic helper constructing a higher layer's config class it was handed — returns are not
counted (the issue's first count, 32, counted returns too).
"""

from __future__ import annotations

import argparse
import ast
import json
import statistics
import sys
from collections import defaultdict
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parent.parent / "src" / "quadcatch"
PYPROJECT = Path(__file__).resolve().parent.parent / "pyproject.toml"
PKG = "quadcatch"


def _module_name(path: Path, root: Path = ROOT) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(tree: ast.AST, module: str, is_pkg: bool) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith(PKG))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[: len(base) - node.level + (1 if is_pkg else 0)]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            if name.startswith(PKG):
                out.add(name)
    return out


def _group(module: str) -> str:
    """The subpackage (``quadcatch.sim``) or top-level module (``quadcatch.config``)."""
    parts = module.split(".")
    return ".".join(parts[:2]) if len(parts) > 1 else module


def _code_lines(node: ast.AST, lines: list[str]) -> int:
    """Lines of code of a function: its span less blank lines, comments and its docstring."""
    start, end = node.lineno, node.end_lineno or node.lineno  # type: ignore[attr-defined]
    body = getattr(node, "body", [])
    doc = (
        body[0]
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
        else None
    )
    skip = set(range(doc.lineno, (doc.end_lineno or doc.lineno) + 1)) if doc else set()
    return sum(
        1
        for i in range(start, end + 1)
        if i not in skip and lines[i - 1].strip() and not lines[i - 1].strip().startswith("#")
    )


def _is_bare_any(node: ast.expr | None) -> bool:
    return (isinstance(node, ast.Name) and node.id == "Any") or (
        isinstance(node, ast.Constant) and node.value == "Any"
    )


def _signature_any(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> tuple[int, int]:
    """(bare-Any parameters, 1 if it returns bare Any) of one function."""
    a = fn.args
    params = [*a.posonlyargs, *a.args, *a.kwonlyargs, *filter(None, (a.vararg, a.kwarg))]
    return sum(_is_bare_any(p.annotation) for p in params), int(_is_bare_any(fn.returns))


def _local_imports(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """quadcatch imports in ``fn``'s own body (nested functions counted with themselves)."""
    n = 0
    stack: list[ast.AST] = list(fn.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            continue
        if isinstance(node, ast.Import):
            n += sum(a.name.startswith(PKG) for a in node.names)
        elif isinstance(node, ast.ImportFrom) and (
            node.level or (node.module or "").startswith(PKG)
        ):
            n += 1
        stack.extend(ast.iter_child_nodes(node))
    return n


def _flag_declarations(tree: ast.AST) -> list[str]:
    """``--flag`` literals declared by ``add_argument(...)`` or ``Option(...)`` calls."""
    out = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or not node.args:
            continue
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
        first = node.args[0]
        literal = isinstance(first, ast.Constant) and isinstance(first.value, str)
        if name in ("add_argument", "Option") and literal and first.value.startswith("--"):
            out.append(first.value)
    return out


def analyse(root: Path = ROOT) -> dict[str, object]:
    graph: dict[tuple[str, str], set[str]] = defaultdict(set)
    modules: dict[str, int] = {}
    functions: list[tuple[str, int, int]] = []  # (qualified name, code lines, parameters)
    any_params: dict[str, int] = defaultdict(int)
    any_returns: dict[str, int] = defaultdict(int)
    any_names: dict[str, int] = defaultdict(int)
    local_imports: dict[str, int] = defaultdict(int)
    flags: dict[str, list[str]] = defaultdict(list)
    for path in sorted(root.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        tree = ast.parse(text)
        name = _module_name(path, root)
        group = _group(name)
        any_names[group] += sum(isinstance(n, ast.Name) and n.id == "Any" for n in ast.walk(tree))
        if name.startswith(f"{PKG}.cli"):
            for flag in _flag_declarations(tree):
                flags[flag].append(name.removeprefix(f"{PKG}.cli."))
        modules[name] = len(text.splitlines())
        lines = text.splitlines()
        for imp in _imports(tree, name, path.name == "__init__.py"):
            a, b = _group(name), _group(imp)
            if a != b and a != PKG:
                graph[(a, b)].add(name.removeprefix(PKG + "."))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                args = node.args
                n_par = len(args.posonlyargs) + len(args.args) + len(args.kwonlyargs)
                functions.append((f"{name}:{node.name}", _code_lines(node, lines), n_par))
                n_any, r_any = _signature_any(node)
                any_params[group] += n_any
                any_returns[group] += r_any
                local_imports[name] += _local_imports(node)
    g = nx.DiGraph(list(graph))
    cycles = sorted(sorted(c) for c in nx.simple_cycles(g) if len(c) == 2)
    sizes = sorted(modules.values())
    flen = sorted(f[1] for f in functions)
    return {
        "edges": {f"{a} -> {b}": sorted(m) for (a, b), m in sorted(graph.items())},
        "two_package_cycles": cycles,
        "strongly_connected": sorted(
            sorted(c) for c in nx.strongly_connected_components(g) if len(c) > 1
        ),
        "modules": {
            "n": len(sizes),
            "median_lines": statistics.median(sizes),
            "over_300": sum(s > 300 for s in sizes),
            "over_400": sum(s > 400 for s in sizes),
            "over_600": sum(s > 600 for s in sizes),
            "largest": sorted(modules.items(), key=lambda kv: -kv[1])[:8],
        },
        "functions": {
            "n": len(flen),
            "median_code_lines": statistics.median(flen),
            "over_60": sum(n > 60 for n in flen),
            "over_100": sum(n > 100 for n in flen),
            "longest": [f[:2] for f in sorted(functions, key=lambda f: -f[1])[:10]],
            "over_12_parameters": sorted([f"{f[0]} ({f[2]})" for f in functions if f[2] > 12]),
        },
        "bare_any": {
            "parameters": sum(any_params.values()),
            "returns": sum(any_returns.values()),
            "names": sum(any_names.values()),
            "per_package": {
                g: [any_params[g], any_returns[g], any_names[g]]
                for g in sorted(any_names)
                if any_params[g] or any_returns[g]
            },
        },
        "function_local_imports": {
            "n": sum(local_imports.values()),
            "largest": sorted(
                ((m, n) for m, n in local_imports.items() if n), key=lambda kv: -kv[1]
            )[:6],
        },
        "flags": {
            "declarations": sum(len(v) for v in flags.values()),
            "distinct": len(flags),
            "duplicated": len([f for f, v in flags.items() if len(v) > 1]),
            "duplicated_declarations": sum(len(v) for v in flags.values() if len(v) > 1),
            "most_declared": sorted(
                ((f, len(v)) for f, v in flags.items() if len(v) > 1), key=lambda kv: -kv[1]
            )[:6],
        },
    }


# ------------------------------------------------------------------------------------------
# --walk: one parameter from the command line to the decision (definitions: the docstring)
# ------------------------------------------------------------------------------------------
WALK_VALUE = 0.0437  # a closing threshold no preset has, so every sighting is the one given
#: the functions that decide the close (qualified names): the rule itself and its callers
_DECISIONS = ("ClosingRule.holds", "CatchController.should_close", "CatchController.closing_rule")


class _Reached(BaseException):
    """Raised by the profiler at the decision (BaseException: no handler of the CLI eats it)."""


def _layers(pyproject: Path = PYPROJECT) -> dict[str, int]:
    """Subpackage → layer height (0 = the top, ``quadcatch.cli``) from the import-linter
    contract of ``pyproject``."""
    import tomllib

    doc = tomllib.loads(pyproject.read_text(encoding="utf-8"))
    contracts = doc["tool"]["importlinter"]["contracts"]
    layers = next(c["layers"] for c in contracts if c["type"] == "layers")
    return {m.strip(): i for i, row in enumerate(layers) for m in row.split("|")}


def _holds(obj: object, depth: int = 2) -> bool:
    """Whether ``obj`` is the walked value or carries it (mapping, sequence, attributes)."""
    if isinstance(obj, bool):
        return False
    if isinstance(obj, float | int):
        return obj == WALK_VALUE
    if isinstance(obj, str):
        return obj.strip() == repr(WALK_VALUE)
    if depth == 0 or isinstance(obj, type):
        return False
    if isinstance(obj, dict):
        return any(_holds(v, depth - 1) for v in obj.values())
    if isinstance(obj, list | tuple):
        return any(_holds(v, depth - 1) for v in obj[:64])
    fields = getattr(obj, "__dict__", None)
    if isinstance(fields, dict):
        return any(_holds(v, depth - 1) for k, v in fields.items() if not k.startswith("__"))
    return False


def _walk(run: object) -> list[tuple[str, str, str]]:
    """The (caller's module, module, function) calls of the walk of :data:`WALK_VALUE` while
    ``run()`` runs, up to the first decision: the calls that receive the value *and* hand it on
    — return it, store it (``self`` holds it on return), or make a call that does; a check that
    only reads it (``require_positive``) is not on the walk."""
    calls: list[tuple[str, str, str]] = []
    carries: list[bool] = []
    open_frames: dict[int, int] = {}  # id(frame) → index in calls, for the frames on the walk

    def parent_index(frame: object) -> int | None:
        back = frame.f_back  # type: ignore[attr-defined]
        while back is not None:
            if id(back) in open_frames:
                return open_frames[id(back)]
            back = back.f_back
        return None

    def mark_up(frame: object) -> None:
        k = parent_index(frame)
        while k is not None and not carries[k]:
            carries[k] = True
            k = parents[k]

    parents: list[int | None] = []

    def profile(frame: object, event: str, arg: object) -> None:
        if event == "return":
            k = open_frames.pop(id(frame), None)
            if k is not None and not carries[k]:
                local = frame.f_locals  # type: ignore[attr-defined]
                if _holds(arg) or ("self" in local and _holds(local["self"])):
                    carries[k] = True
                    mark_up(frame)
            return
        if event != "call":
            return
        mod = frame.f_globals.get("__name__", "")  # type: ignore[attr-defined]
        if not mod.startswith(PKG + "."):
            return
        code = frame.f_code  # type: ignore[attr-defined]
        n_args = code.co_argcount + code.co_kwonlyargcount
        n_args += bool(code.co_flags & 0x04) + bool(code.co_flags & 0x08)
        local = frame.f_locals  # type: ignore[attr-defined]
        reads = any("t_thresh" in n for n in (*code.co_names, *code.co_varnames))
        reads = reads or any(isinstance(c, str) and "t_thresh" in c for c in code.co_consts)
        on_walk = False
        for name in code.co_varnames[:n_args]:
            v = local.get(name)
            if _holds(v, depth=0 if not reads else 2) or (
                isinstance(v, dict | list | tuple) and _holds(v, 1)
            ):
                on_walk = True
                break
        if not on_walk:
            return
        back = frame.f_back  # type: ignore[attr-defined]
        caller = back.f_globals.get("__name__", "") if back is not None else ""
        parents.append(parent_index(frame))
        calls.append((caller, mod, code.co_qualname))
        carries.append(False)
        open_frames[id(frame)] = len(calls) - 1
        if code.co_qualname in _DECISIONS:
            carries[-1] = True
            mark_up(frame)
            raise _Reached

    sys.setprofile(profile)
    try:
        run()  # type: ignore[operator]
    except _Reached:
        pass
    finally:
        sys.setprofile(None)
    return [c for c, keep in zip(calls, carries, strict=True) if keep]


def _walk_runs(tmp: Path) -> dict[str, object]:
    """The four paths the closing threshold takes to the controller."""
    from quadcatch.cli.main import main as cli

    v = repr(WALK_VALUE)
    common = ["--object", "D", "--seed", "0"]
    toml = tmp / "episode.toml"
    toml.write_text(f"[episode]\nt_thresh_s = {v}\n", encoding="utf-8")

    def env() -> None:
        import numpy as np

        from quadcatch.envs.catch_env import CatchEnv

        e = CatchEnv(object_name="D", t_thresh_s=WALK_VALUE, action_mode="residual")
        e.reset(seed=0)
        for _ in range(2000):
            e.step(np.zeros(e.action_space.shape))

    return {
        "catch": lambda: cli(["catch", "--t-thresh", v, *common, "--json"]),
        "run": lambda: cli(["run", "--camera", "sim", "--robot", "sim", "--t-thresh", v,
                            *common, "--json"]),
        "campaign": lambda: cli(["campaign", "--methods", "gmm", "--throws", "1", "--seed", "0",
                                 "--object", "D", "--perception", "oracle", "--config",
                                 str(toml), "--out", str(tmp / "camp"), "--no-progress"]),
        "env": env,
    }  # fmt: skip


def walks() -> dict[str, dict[str, object]]:
    """Each path's walk: its calls' modules in order, their number, the climbs, whether the
    decision was reached."""
    import contextlib
    import io
    import tempfile

    layer = _layers()
    out: dict[str, dict[str, object]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, run in _walk_runs(Path(tmp)).items():
            with contextlib.redirect_stdout(io.StringIO()):
                calls = _walk(run)
            mods = list(dict.fromkeys(m for _, m, _ in calls))
            climbs = sorted({
                f"{a} -> {b}:{f}"
                for a, b, f in calls
                if a.startswith(PKG + ".") and layer.get(_group(b), 99) < layer.get(_group(a), 99)
            })  # fmt: skip
            out[name] = {
                "reached": bool(calls) and calls[-1][2] in _DECISIONS,
                "modules": mods,
                "n_modules": len(mods),
                "climbs": climbs,
                "calls": [f"{m}:{f}" for _, m, f in calls],
            }
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--edges", action="store_true", help="list the modules behind every edge")
    ap.add_argument("--root", type=Path, default=ROOT, help="the package folder to measure")
    ap.add_argument(
        "--walk",
        action="store_true",
        help="run the closing threshold's four paths and print their walks",
    )
    args = ap.parse_args()
    if args.walk:
        w = walks()
        if args.json:
            print(json.dumps(w, indent=1))
            return 0
        for name, r in w.items():
            print(
                f"{name}: {r['n_modules']} modules, {len(r['climbs'])} climbs, decision "
                f"{'reached' if r['reached'] else 'NOT reached'}"
            )
            print("  " + " -> ".join(m.removeprefix(PKG + ".") for m in r["modules"]))
            for c in r["climbs"]:
                print(f"  climb: {c}")
        return 0
    rep = analyse(args.root)
    if args.json:
        print(json.dumps(rep, indent=1))
        return 0
    print("import graph between subpackages (lazy imports included):")
    for edge, mods in rep["edges"].items():  # type: ignore[union-attr]
        print(f"  {edge}" + (f"   [{', '.join(mods)}]" if args.edges else f"   ({len(mods)})"))
    print(f"two-package cycles: {rep['two_package_cycles']}")
    print(f"strongly connected groups: {rep['strongly_connected']}")
    print(f"modules: {rep['modules']}")
    print(f"functions: {rep['functions']}")
    print(f"bare Any (parameters, returns, names): {rep['bare_any']}")
    print(f"function-local imports: {rep['function_local_imports']}")
    print(f"flag declarations: {rep['flags']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
