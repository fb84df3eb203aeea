"""The package's layers run one way: the import-linter contracts in pyproject.toml hold.

Each check runs ``lint-imports`` (import-linter's own command, through its Python entry point)
in a fresh interpreter whose working directory holds the package to check, so it analyses
that tree whatever ``inei`` the test process imported.
"""
import shutil
import subprocess
import sys

from tests.paths import ROOT

LINT_IMPORTS = ("import sys; from importlinter.cli import lint_imports; "
                "sys.exit(lint_imports(config_filename='pyproject.toml', no_cache=True, no_logo=True))")
BAD_IMPORT = "from . import api  # noqa: F401  (vector maths importing the api: against the layers)\n"


def lint_imports(tree):
    """(exit status, report) of import-linter run on the ``inei`` package and pyproject.toml in ``tree``."""
    run = subprocess.run([sys.executable, "-c", LINT_IMPORTS], cwd=tree, capture_output=True, text=True)
    return run.returncode, run.stdout + run.stderr


def test_the_import_contracts_are_kept():
    status, report = lint_imports(ROOT)
    assert status == 0, report


def test_a_lower_layer_importing_a_higher_one_breaks_the_contract(tmp_path):
    shutil.copytree(ROOT / "inei", tmp_path / "inei", ignore=shutil.ignore_patterns("__pycache__", "data"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path)
    with open(tmp_path / "inei" / "vecmath.py", "a", encoding="utf-8") as vecmath:
        vecmath.write(BAD_IMPORT)
    status, report = lint_imports(tmp_path)
    assert status != 0
    assert "inei.vecmath is not allowed to import inei.api" in report
