"""Measures of the code's shape that docs/architecture.md states: run ``python scripts/code_metrics.py [TREE]``.

- the largest signature of a compiled function (parameters of any ``@njit`` function);
- the longest function in ``inei/integrators/`` (lines from ``def`` to its last line);
- the functions whose code (docstrings and comments aside) computes the lecture's distance
  attenuation d = 1/(s_c + s_l r + s_q r²) (a sum ``s_c + s_l …``, or the same from a table's
  columns), and those that compute its spot factor C_spot (a cosine to the spot axis compared
  with the cutoff's cosine).
"""
from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

D_PATTERN = re.compile(r"s_c \+ s_l|ATTENUATION\] \+")
SPOT_PATTERN = re.compile(r"cos_to_axis [<>]=? cos_cutoff")


def compiled_functions(tree: Path):
    for path in sorted((tree / "inei").rglob("*.py")):
        module = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(module):
            if isinstance(node, ast.FunctionDef) and any(
                    "njit" in ast.unparse(decorator) for decorator in node.decorator_list):
                yield path.relative_to(tree), node


def functions(tree: Path, folder: str):
    for path in sorted((tree / folder).rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef):
                yield path.relative_to(tree), node


class _NoStrings(ast.NodeTransformer):
    """Strings (docstrings, messages, f-strings) become empty: only computations remain."""

    def visit_Constant(self, node):
        return ast.Constant("") if isinstance(node.value, str) else node

    def visit_JoinedStr(self, node):
        return ast.Constant("")


def code_of(node: ast.FunctionDef) -> str:
    """The function's code without strings (ast.unparse drops comments)."""
    return ast.unparse(_NoStrings().visit(ast.parse(ast.unparse(node))))


def falloff_places(tree: Path, pattern) -> list[str]:
    """Innermost functions whose code matches ``pattern``."""
    places = []
    for path, node in functions(tree, "inei"):
        inner = [child for child in ast.walk(node) if isinstance(child, ast.FunctionDef) and child is not node]
        if pattern.search(code_of(node)) and not any(pattern.search(code_of(child)) for child in inner):
            places.append(f"{path}: {node.name}")
    return places


def main(tree: Path) -> None:
    path, node = max(compiled_functions(tree), key=lambda item: len(item[1].args.args))
    print(f"largest compiled signature: {len(node.args.args)} parameters ({path}: {node.name})")
    path, node = max(functions(tree, "inei/integrators"), key=lambda item: item[1].end_lineno - item[1].lineno + 1)
    print(f"longest function in inei/integrators: {node.end_lineno - node.lineno + 1} lines ({path}: {node.name})")
    for name, pattern in (("d", D_PATTERN), ("C_spot", SPOT_PATTERN)):
        places = falloff_places(tree, pattern)
        print(f"functions computing {name}: {len(places)} ({'; '.join(places)})")


if __name__ == "__main__":
    import signal

    signal.signal(signal.SIGPIPE, signal.SIG_DFL)   # piped into head: stop quietly
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1])
