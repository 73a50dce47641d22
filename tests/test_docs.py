"""The README's quick start is what CI runs, and the documented commands exist."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def readme_commands():
    return re.findall(r"```sh\n(.+?)\n```", (ROOT / "README.md").read_text())


def test_ci_runs_exactly_the_readme_test_command():
    commands = readme_commands()
    test_command = next(c for c in commands if "pytest" in c and "[test]" in c)
    ci_lines = [line for line in (ROOT / ".ci" / "run").read_text().splitlines()
                if line and not line.startswith("#")]
    assert ci_lines[-1] == test_command


def test_quick_start_runs_the_built_in_simulated_body():
    first = readme_commands()[0]
    assert first == "python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/bodypad demo fps"


def test_every_transport_module_documents_its_grammar():
    from bodypad.transports import SCHEMES, transport_class

    for scheme in SCHEMES:
        cls = transport_class(scheme)
        module_doc = __import__(cls.__module__, fromlist=["_"]).__doc__
        assert cls.GRAMMAR.startswith(f"{scheme}://")
        assert f"{scheme}://" in module_doc
