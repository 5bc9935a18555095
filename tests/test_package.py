"""Packaging and architecture rules: no import cycles, the core never loads a viz library
(not even lazily), modules and classes stay small, and the public API resolves."""

from __future__ import annotations

import ast
import importlib
import pkgutil
import subprocess
import sys
import textwrap
from pathlib import Path

import alp3d_core

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("alp3d_cli", "alp3d_core", "alp3d_viz")
VIZ_LIBRARIES = ("viser", "rerun", "matplotlib", "alp3d_viz", "playwright")


def _modules() -> dict[str, Path]:
    """Every module of the three packages: dotted name -> file."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The project modules ``name`` imports anywhere in its file (inside functions too)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            # `from pkg import mod` imports the module pkg.mod when there is one.
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base
                       for a in node.names]
        else:
            continue
        found |= {t for t in targets if t in known and t != name}
    return found


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles() -> None:
    modules = _modules()
    known = set(modules)
    graph = {name: _imports(name, path, known) for name, path in modules.items()}
    assert _cycles(graph) == []
    # The checker itself can fail: a planted cycle is found.
    planted = {**graph, "alp3d_core.config": graph["alp3d_core.config"] | {"alp3d_core.e3"}}
    assert _cycles(planted)


def test_layers_point_one_way() -> None:
    """The core imports neither the viz nor the command line, anywhere in its files; the viz
    does not import the command line; only ``e3`` and ``training`` import ``e3``."""
    modules = _modules()
    known = set(modules) | set(VIZ_LIBRARIES)
    for name, path in modules.items():
        tree = ast.parse(path.read_text())
        top = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
               for a in n.names}
        top |= {(n.module or "").split(".")[0] for n in ast.walk(tree)
                if isinstance(n, ast.ImportFrom) and not n.level}
        mine = _imports(name, path, known)
        if name.startswith("alp3d_core.") or name == "alp3d_core":
            assert not top & {*VIZ_LIBRARIES, "alp3d_cli"}, f"{name} imports {top}"
            may_run_e3 = name == "alp3d_core" or name.startswith(("alp3d_core.e3",
                                                                   "alp3d_core.training"))
            if not may_run_e3:
                assert not {m for m in mine if m.startswith("alp3d_core.e3")}, name
        if name.startswith("alp3d_viz"):
            assert "alp3d_cli" not in top, name


_BLOCKER = textwrap.dedent("""
    import importlib.abc, sys, traceback
    BLOCKED = {blocked!r}
    attempts = []

    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                frames = [f.filename for f in traceback.extract_stack()]
                attempts.append((name, [f for f in frames if "alp3d_core" in f]))
                raise ImportError(f"blocked: {{name}}")
            return None

    sys.meta_path.insert(0, Block())
""")


def _run_blocked(body: str) -> subprocess.CompletedProcess[str]:
    code = _BLOCKER.format(blocked=VIZ_LIBRARIES) + textwrap.dedent(body)
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          cwd=ROOT, timeout=300, check=False)


def test_core_modules_and_cli_load_no_viz_library() -> None:
    """Every core module imports, and ``alp3d --help`` / ``alp3d e3 --help`` run, with the viz
    libraries blocked; no core code even tries to load one."""
    out = _run_blocked("""
        import pkgutil, contextlib, io
        import alp3d_core
        names = [m.name for m in pkgutil.walk_packages(alp3d_core.__path__, "alp3d_core.")]
        for n in names:
            __import__(n)
        from alp3d_cli.main import main
        for argv in (["--help"], ["e3", "--help"]):
            with contextlib.redirect_stdout(io.StringIO()) as text:
                try:
                    main(argv)
                except SystemExit as exc:
                    assert exc.code == 0, (argv, exc.code)
            assert "usage: alp3d" in text.getvalue()
        loaded = [m for m in sys.modules if m.split(".")[0] in BLOCKED]
        from_core = [a for a in attempts if a[1]]
        print(len(names), loaded, from_core)
    """)
    assert out.returncode == 0, out.stderr
    count, rest = out.stdout.strip().split(" ", 1)
    assert int(count) > 30
    assert rest == "[] []", rest


def test_the_blocker_sees_a_viz_import() -> None:
    out = _run_blocked("""
        try:
            import viser
        except ImportError:
            pass
        print([a[0] for a in attempts])
    """)
    assert out.stdout.strip() == "['viser']", out.stderr


def test_modules_and_classes_are_small() -> None:
    big = []
    for name, path in _modules().items():
        src = path.read_text()
        if len(src.splitlines()) > 400:
            big.append(f"{name}: {len(src.splitlines())} lines")
        for node in ast.walk(ast.parse(src)):
            if isinstance(node, ast.ClassDef) and node.end_lineno is not None \
                    and node.end_lineno - node.lineno + 1 > 250:
                big.append(f"{name}.{node.name}: {node.end_lineno - node.lineno + 1} lines")
    assert big == []


def test_public_api_names_resolve() -> None:
    for name in alp3d_core.__all__:
        assert getattr(alp3d_core, name) is not None
    for pkg in PACKAGES:
        root = importlib.import_module(pkg)
        for info in pkgutil.walk_packages(root.__path__, f"{pkg}."):
            if pkg == "alp3d_cli" and info.name == "alp3d_cli.__main__":
                continue
            mod = importlib.import_module(info.name)
            for name in getattr(mod, "__all__", ()):
                assert hasattr(mod, name), f"{info.name}.{name}"
