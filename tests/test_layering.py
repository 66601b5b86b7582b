"""The import graph, layer by layer: ``ubet`` (physics and ``ubet.io`` readers) at the bottom,
``calib`` and ``surrogates`` above it and independent of each other, the command line
(``ubetcli``) on top, the only package that imports ubet, calib and surrogates together.

Every module's imports are parsed (``ast``: module level and inside functions, relative imports
resolved, ``importlib.import_module("...")`` and ``__import__("...")`` with a literal name
included), so a lazy import inside a function breaks the layering as much as one at the top.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: package -> layer; a module may import its own package and packages of lower layers only
LAYERS = {"ubet": 0, "calib": 1, "surrogates": 1, "ubetcli": 2}
#: the repository's other top-level folders: scripts and tests, never imported by a package
OUTSIDE = ("tests", "validation", "benchmarks", "examples", "data")


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_modules(source: str, module: str, is_package: bool = False) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``source`` (the module ``module``)."""
    out = []
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.append((node.lineno, name))
            if node.module is None or node.level:  # from . import x: x may be a module
                out += [(node.lineno, f"{name}.{a.name}") for a in node.names]
        elif (
            isinstance(node, ast.Call)
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            f = node.func
            fname = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if fname in ("import_module", "__import__"):
                out.append((node.lineno, node.args[0].value))
    return sorted(out)


def violations(source: str, module: str, is_package: bool = False) -> list[str]:
    """Every import of ``module`` that breaks the layering, as ``module:line imports name``."""
    own = module.split(".")[0]
    bad = []
    for line, name in imported_modules(source, module, is_package):
        top = name.split(".")[0]
        if top in OUTSIDE:
            bad.append(f"{module}:{line} imports {name} (scripts and tests are not importable)")
        elif top in LAYERS and top != own and LAYERS[top] >= LAYERS[own]:
            bad.append(
                f"{module}:{line} imports {name} ({top} is layer {LAYERS[top]}, "
                f"{own} layer {LAYERS[own]})"
            )
    return bad


def package_modules():
    for pkg in LAYERS:
        yield from sorted((ROOT / pkg).rglob("*.py"))


def test_every_package_module_respects_the_layers():
    paths = list(package_modules())
    assert len(paths) > 30  # the walk found the packages
    bad = []
    for path in paths:
        bad += violations(path.read_text(), module_name(path), path.name == "__init__.py")
    assert not bad, "\n".join(bad)


def test_the_command_line_is_the_only_package_importing_all_three():
    """ubetcli imports ubet, calib and surrogates; no other package imports more than its own
    and ubet."""
    seen: dict = {pkg: set() for pkg in LAYERS}
    for path in package_modules():
        mod = module_name(path)
        for _, name in imported_modules(path.read_text(), mod, path.name == "__init__.py"):
            if name.split(".")[0] in LAYERS:
                seen[mod.split(".")[0]].add(name.split(".")[0])
    assert seen["ubetcli"] >= {"ubet", "calib", "surrogates"}
    assert seen["ubet"] == {"ubet"}
    assert seen["calib"] == {"calib", "ubet"} and seen["surrogates"] == {"surrogates", "ubet"}


@pytest.mark.parametrize(
    "source, module, expected",
    [
        (
            "def f():\n    from calib.model import x\n",
            "ubet.sweep",
            "ubet.sweep:2 imports calib.model",
        ),
        ("import surrogates.train\n", "calib.predict", "calib.predict:1 imports surrogates.train"),
        ("from calib import predict\n", "surrogates.train", "surrogates.train:1 imports calib"),
        ("def f():\n    import ubetcli.main\n", "ubet.io.cases", "ubet.io.cases:2 imports ubetcli"),
        (
            "import importlib\nm = importlib.import_module('calib.sweep')\n",
            "ubet.sweep",
            "ubet.sweep:2 imports calib.sweep",
        ),
        ("from ..cli import main\n", "ubet.io.runs", "ubet.io.runs:1 imports ubet.cli"),  # allowed
        (
            "from validation.accuracy import x\n",
            "calib.report",
            "calib.report:1 imports validation",
        ),
    ],
)
def test_the_check_finds_lazy_relative_and_dynamic_imports(source, module, expected):
    bad = violations(source, module)
    if module == "ubet.io.runs":  # a relative import inside ubet stays inside ubet
        assert not bad and (1, "ubet.cli") in imported_modules(source, module)
    else:
        assert len(bad) == 1 and bad[0].startswith(expected), bad


def test_upward_and_sideways_imports_are_allowed_only_from_above():
    assert not violations(
        "from calib.predict import x\nimport surrogates\nimport ubet\n", "ubetcli.compose"
    )
    assert not violations("from ubet.io import read_toml\n", "surrogates.train")
    assert violations("from ubetcli.compose import x\n", "calib.predict")


def test_pyproject_ships_the_layers_and_the_console_script_on_top():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert meta["project"]["scripts"]["ubet"] == "ubetcli.main:main"
    shipped = {p.split(".")[0] for p in meta["tool"]["setuptools"]["packages"]}
    assert shipped == set(LAYERS)
    assert not (ROOT / "ubet" / "cli.py").exists()


def test_importing_all_of_ubet_loads_no_higher_package():
    """At run time too: every module of ubet imported, nothing of calib, surrogates or the
    command line is loaded."""
    code = (
        "import pkgutil, importlib, sys, ubet\n"
        "for m in pkgutil.walk_packages(ubet.__path__, 'ubet.'):\n"
        "    importlib.import_module(m.name)\n"
        "print(sorted({n.split('.')[0] for n in sys.modules} & {'calib', 'surrogates', "
        "'ubetcli'}))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
