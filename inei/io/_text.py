"""Text helpers shared by the line-based mesh formats (OBJ, MTL): decoding, lines, numbers.

Numbers follow the C ``strtod`` grammar without its extensions: ``[+-]`` digits with an
optional fraction and exponent (``1``, ``2.``, ``.8e-1``, ``+1e+2``). ``3.1+e2``, hex
floats, Python's ``1_000`` and words such as ``nan`` are malformed here; ``nan``, ``inf``
and MSVC's ``1.#INF`` / ``1.#IND`` are recognised only to say "not finite" in the error.
"""
from __future__ import annotations

import codecs
import re
from os import PathLike

from ..errors import InputError
from .inputs import quoted

FLOAT = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
FLOAT_TOKEN = re.compile(FLOAT)
NON_FINITE_TOKEN = re.compile(r"[+-]?(?:nan|inf(?:inity)?|\d*\.?\d*#(?:inf|ind|qnan|snan)\w*)", re.IGNORECASE)

BOMS = (  # longest first: the UTF-32 LE mark begins with the UTF-16 LE one
    (codecs.BOM_UTF32_LE, "utf-32-le"),
    (codecs.BOM_UTF32_BE, "utf-32-be"),
    (codecs.BOM_UTF8, "utf-8"),
    (codecs.BOM_UTF16_LE, "utf-16-le"),
    (codecs.BOM_UTF16_BE, "utf-16-be"),
)


def decode_text(data: bytes, file: str | PathLike) -> str:
    """Decode a text file: a byte-order mark picks UTF-8/16/32, else UTF-8, else Latin-1.

    Line endings are normalised to ``\\n`` (CRLF and lone CR both end a line).
    """
    for bom, encoding in BOMS:
        if data.startswith(bom):
            try:
                text = data[len(bom):].decode(encoding)
            except UnicodeDecodeError as error:
                raise InputError(file, "encoding", f"not valid {encoding.upper()} text ({error.reason})") from None
            break
    else:
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError:
            text = data.decode("latin-1")  # legacy exporters write names in the local code page
    if "\0" in text:
        raise InputError(file, "encoding", "contains NUL bytes: a binary file, or UTF-16 without a byte-order mark")
    return text.replace("\r\n", "\n").replace("\r", "\n")


def logical_lines(text: str, continue_lines: bool = True):
    """Yield ``(line_number, line)`` with backslash continuations joined.

    A line whose last non-blank character is ``\\`` continues on the next one; the number
    is that of the first physical line. Comment lines (first non-blank ``#``) never
    continue, so a comment ending in a Windows folder cannot swallow the next statement.
    """
    lines = text.split("\n")
    index = 0
    while index < len(lines):
        number = index + 1
        line = lines[index]
        index += 1
        if continue_lines and not line.lstrip().startswith("#"):
            while line.rstrip().endswith("\\") and index < len(lines):
                line = line.rstrip()[:-1] + " " + lines[index]
                index += 1
            if line.rstrip().endswith("\\"):  # continuation at end of file: nothing to join
                line = line.rstrip()[:-1]
        yield number, line


def strip_comment(line: str) -> str:
    """``line`` without a trailing ``# comment`` (a ``#`` at the start or after a blank)."""
    position = line.find("#")
    while position > 0 and not line[position - 1].isspace():
        position = line.find("#", position + 1)
    return line if position < 0 else line[:position]


def parse_float(token: str, file, field: str, what: str) -> float:
    """One finite number in the strict grammar above, or an InputError naming ``what``."""
    if FLOAT_TOKEN.fullmatch(token):
        value = float(token)
        if value - value == 0:  # finite (``1e999`` overflows to inf)
            return value
        raise InputError(file, field, f"{what} {quoted(token)} overflows to infinity")
    if NON_FINITE_TOKEN.fullmatch(token):
        raise InputError(file, field, f"{what} {quoted(token)} is not a finite number")
    raise InputError(file, field, f"{what} {quoted(token)} is not a number")


def parse_floats(tokens, file, field: str, what: str) -> list[float]:
    """Finite numbers (see :func:`parse_float`)."""
    return [parse_float(token, file, field, what) for token in tokens]

