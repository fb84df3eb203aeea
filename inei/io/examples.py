"""The example scenes that ship inside the package, and copying them out.

The scene files are ``inei/examples/*.toml``; the few files they read (the Cornell box OBJ
and MTL, one HDR environment map, with their licence notes in ``assets/SOURCES.md``) are in
``inei/examples/assets/``. Scene files name their assets relative to themselves, so a copy
of the folder renders anywhere.
"""
from __future__ import annotations

import os
import shutil
import tomllib
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError

EXAMPLES_DIR = Path(__file__).resolve().parents[1] / "examples"
JOBS_FOLDER = "jobs"
ASSETS_FOLDER = "assets"


@dataclass(frozen=True)
class Example:
    """One example scene: its file name, and the ``title`` and ``description`` it declares."""

    name: str
    path: Path
    title: str
    description: str


def list_examples(folder: str | os.PathLike = EXAMPLES_DIR) -> list[Example]:
    """The example scenes in ``folder``, sorted by file name.

    Only the top-level ``title`` and ``description`` keys are read (no validation, no numba):
    a file that does not parse is still listed, with an empty title.
    """
    examples = []
    for path in sorted(Path(folder).glob("*.toml")):
        try:
            table = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            table = {}
        title, description = table.get("title", ""), table.get("description", "")
        examples.append(Example(path.name, path, str(title), " ".join(str(description).split())))
    return examples


def example_files(folder: str | os.PathLike = EXAMPLES_DIR) -> list[Path]:
    """Every file a copy needs, relative to ``folder``: the scene files, the batch jobs and the assets folder."""
    folder = Path(folder)
    files = [path.relative_to(folder) for path in sorted(folder.glob("*.toml"))]
    files += [path.relative_to(folder) for path in sorted((folder / JOBS_FOLDER).glob("*.toml"))]
    files += [path.relative_to(folder) for path in sorted((folder / ASSETS_FOLDER).rglob("*")) if path.is_file()]
    return files


def copy_examples(destination: str | os.PathLike, overwrite: bool = False,
                  folder: str | os.PathLike = EXAMPLES_DIR, field: str = "DIR") -> list[Path]:
    """Copy the example scenes and their assets into ``destination`` (created if missing).

    Parameters
    ----------
    destination : path
        The folder to copy into; existing files in it are kept unless ``overwrite``.
    overwrite : bool
        Replace files of the same name; without it, any such file is an ``InputError``
        and nothing is copied.
    folder : path
        Where the examples are (default: the package's own).
    field : str
        How the destination is named in an error line (the CLI's argument).

    Returns
    -------
    list of Path
        The files written, in ``destination``.
    """
    destination, folder = Path(destination), Path(folder)
    if destination.exists() and not destination.is_dir():
        raise InputError(destination, field, "is not a folder")
    files = example_files(folder)
    if not overwrite:
        clashes = [relative for relative in files if (destination / relative).exists()]
        if clashes:
            raise InputError(destination / clashes[0], field,
                             f"already exists ({len(clashes)} of the {len(files)} files do); "
                             "use --force to overwrite")
    written = []
    try:
        for relative in files:
            target = destination / relative
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(folder / relative, target)
            written.append(target)
    except OSError as error:
        raise InputError(destination, field, f"cannot write: {error.strerror or type(error).__name__}") from None
    return written
