"""The README's commands and its Python example stay true."""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _readme() -> str:
    with open(os.path.join(ROOT, "README.md")) as fh:
        return fh.read()


def test_first_lines_give_the_two_commands():
    block = re.search(r"```bash\n(.*?)```", _readme(), re.S).group(1)
    commands = [ln for ln in block.splitlines() if ln and not ln.startswith("#")]
    assert commands[0] == ("python3 -m venv .venv && .venv/bin/pip install -e '.[dev]' && "
                           ".venv/bin/python scripts/dubins.py")
    assert commands[1] == ".venv/bin/python -m pytest"
    with open(os.path.join(ROOT, ".ci", "run")) as fh:
        assert ".venv/bin/python -m pytest" in fh.read()


def test_python_example_runs_and_every_run_succeeds():
    code = re.search(r"```python\n(.*?)```", _readme(), re.S).group(1)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, timeout=600, check=True,
                         env={**os.environ, "MPLBACKEND": "Agg"})
    assert out.stdout.startswith("100/100 succeeded (100.0%)")
    assert "all_met_spec=True" in out.stdout


def _script(name: str):
    """The script as a module, loaded as `python scripts/NAME.py` would (its folder first on
    the path, where the benchmarks find their shared problems)."""
    folder = os.path.join(ROOT, "scripts")
    spec = importlib.util.spec_from_file_location(f"readme_{name}",
                                                  os.path.join(folder, f"{name}.py"))
    module = importlib.util.module_from_spec(spec)
    sys.path.insert(0, folder)
    try:
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(folder)
    return module


def test_every_script_command_of_the_readme_parses():
    blocks = re.findall(r"```bash\n(.*?)```", _readme(), re.S)[1:]
    commands = [shlex.split(ln, comments=True) for b in blocks for ln in b.splitlines()
                if ln.startswith("python scripts/")]
    assert len(commands) >= 5
    for argv in commands:
        name = os.path.splitext(os.path.basename(argv[1]))[0]
        _script(name).parse(argv[2:])  # argparse exits on an unknown or malformed flag
