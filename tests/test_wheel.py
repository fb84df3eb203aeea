"""The wheel is complete: built, installed into a fresh virtual environment, the README's commands work there.

The slow test builds the wheel (``pip wheel``), installs it with its dependencies into a new
virtual environment without the system's packages, and runs, in an empty folder, every
``inei`` command line of the README's shell blocks (``inei examples copy`` first) and every
Python block. Nothing of the repository is on the path there: only what the wheel holds.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tests.paths import EXAMPLES, ROOT

README = ROOT / "README.md"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.MULTILINE | re.DOTALL)
SHELL_LANGUAGES = ("", "bash", "sh", "console")
PROMPT = "$ "
INSTALL_SECONDS = 1800      # pip resolving and downloading the dependencies into the new environment
COMMAND_SECONDS = 900       # one README command, compiling kernels in a fresh environment included


def readme_blocks(text: str, languages) -> list[str]:
    """The bodies of the README's fenced blocks in one of ``languages``, in order."""
    return [body for language, body in FENCE.findall(text) if language in languages]


def readme_inei_commands(text: str) -> list[str]:
    """Every command line of the shell blocks that runs ``inei`` (continuation lines joined, prompts dropped)."""
    commands = []
    for body in readme_blocks(text, SHELL_LANGUAGES):
        for line in body.replace("\\\n", " ").splitlines():
            line = line.strip().removeprefix(PROMPT)
            if line.startswith("inei "):
                commands.append(line)
    return commands


def test_readme_commands_are_found_and_name_shipped_examples():
    text = README.read_text(encoding="utf-8")
    commands = readme_inei_commands(text)
    assert any(command.startswith("inei examples copy examples") for command in commands)
    assert any(command.startswith("inei render") for command in commands)
    named = {name for command in commands for name in re.findall(r"examples/(\w+\.toml)", command)}
    named |= {name for body in readme_blocks(text, ("python",)) for name in re.findall(r"examples/(\w+\.toml)", body)}
    assert named and all((EXAMPLES / name).is_file() for name in named), named


def run(command, cwd: Path, env: dict, timeout: float, shell: bool = False):
    done = subprocess.run(command, cwd=cwd, env=env, timeout=timeout, shell=shell, capture_output=True, text=True,
                          executable="/bin/bash" if shell else None)
    assert done.returncode == 0, f"{command!r} exited {done.returncode}:\n{done.stdout[-2000:]}\n{done.stderr[-4000:]}"
    return done


@pytest.mark.slow
def test_readme_commands_work_after_installing_the_wheel_into_a_fresh_venv(tmp_path):
    dist, venv, work = tmp_path / "dist", tmp_path / "venv", tmp_path / "work"
    work.mkdir()
    env = {key: value for key, value in os.environ.items()
           if key not in ("PYTHONPATH", "NUMBA_CACHE_DIR", "VIRTUAL_ENV", "PYTHONHOME")}
    run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(ROOT)], tmp_path, env,
        INSTALL_SECONDS)
    wheel, = dist.glob("inei-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = {f"inei/examples/{path.relative_to(EXAMPLES).as_posix()}" for path in EXAMPLES.rglob("*")
               if path.is_file() and "__pycache__" not in path.parts}
    assert shipped <= names, sorted(shipped - names)

    run([sys.executable, "-m", "venv", str(venv)], tmp_path, env, INSTALL_SECONDS)
    python = venv / "bin" / "python"
    run([str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check", str(wheel)], tmp_path, env,
        INSTALL_SECONDS)
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(venv)
    where = run([str(python), "-c", "import inei; print(inei.__file__)"], work, env, COMMAND_SECONDS).stdout
    assert Path(where.strip()).is_relative_to(venv), where

    text = README.read_text(encoding="utf-8")
    commands = readme_inei_commands(text)
    copies = [command for command in commands if command.startswith("inei examples copy")]
    for command in copies + [command for command in commands if command not in copies]:
        run(command, work, env, COMMAND_SECONDS, shell=True)    # the copy first: the README's opening example uses it
    for block in readme_blocks(text, ("python",)):
        run([str(python), "-c", block], work, env, COMMAND_SECONDS)
    assert (work / "examples" / "assets" / "CornellBox-Original.obj").is_file()
    assert (work / "phong_vs_blinn.png").stat().st_size > 0
