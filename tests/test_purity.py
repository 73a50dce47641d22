"""core/ and protocol/ stay pure: no I/O, clocks, threads, sockets or device libraries."""

import ast
import subprocess
import sys
from pathlib import Path

import bodypad

PACKAGE = Path(bodypad.__file__).parent
PURE_DIRS = ("core", "protocol")
FORBIDDEN_IMPORTS = {"serial", "pynput", "evdev", "threading", "socket", "select", "selectors", "asyncio",
                     "subprocess", "time", "logging", "os", "io", "pathlib", "shutil", "signal",
                     "multiprocessing", "concurrent", "urllib", "http", "tempfile"}
FORBIDDEN_MODULES = ("serial", "pynput", "evdev", "threading", "socket", "select", "asyncio", "subprocess")


def pure_sources():
    for name in PURE_DIRS:
        yield from sorted((PACKAGE / name).rglob("*.py"))


def test_pure_packages_have_sources():
    assert len(list(pure_sources())) >= 5


def test_no_forbidden_import_statements():
    offenders = []
    for path in pure_sources():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            for name in names:
                if name.split(".")[0] in FORBIDDEN_IMPORTS:
                    offenders.append(f"{path.relative_to(PACKAGE)}:{node.lineno} imports {name}")
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "open":
                offenders.append(f"{path.relative_to(PACKAGE)}:{node.lineno} calls open()")
    assert offenders == []


def test_importing_pure_packages_pulls_in_no_io_modules():
    # numpy and scipy (allowed dependencies) load threading/socket themselves, so compare against them.
    script = f"""
import sys, pkgutil, importlib
import numpy, scipy.spatial.transform, scipy.signal
before = set(sys.modules)
import bodypad
for pkg in {PURE_DIRS!r}:
    mod = importlib.import_module('bodypad.' + pkg)
    for info in pkgutil.walk_packages(mod.__path__, mod.__name__ + '.'):
        importlib.import_module(info.name)
new = set(sys.modules) - before
print(sorted(m for m in new if m.split('.')[0] in {FORBIDDEN_MODULES!r}))
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr
