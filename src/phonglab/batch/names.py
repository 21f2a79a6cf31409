"""Job name templates of a jobs file: parsing, file-name-safe values, and the name of each job.

A template is literal text and ``{fields}``: ``{scene}``, ``{index}`` or ``{KEY}`` (see `phonglab.batch.jobs`).
Its literal text and every name it gives are checked not to leave OUTDIR.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any, Protocol

from .._validate import PLAIN_NAME
from ..errors import NO_VALUE, InputError, JobsError
from .keys import format_key, lookup_key

__all__ = ["DEFAULT_TEMPLATE", "Template", "job_name", "parse_template", "sanitise"]

DEFAULT_TEMPLATE = "{scene}-{index}"
"""The name template of a jobs file that gives none."""
_SPECIAL_FIELDS = ("scene", "index")
_UNSAFE_RUN = re.compile(r"[^A-Za-z0-9._-]+")
_MAX_NAME = 200
"""The longest job name, in characters."""


class Reader(Protocol):
    """What the templates need of a jobs document's reader: its errors and its key parsing."""

    def error(self, where: str, reason: str, value: Any = NO_VALUE) -> JobsError: ...

    def key(self, text: str, where: str) -> tuple[str | int, ...]: ...


class _Scene(Protocol):
    """What a job's name needs of its scene file: the reference the jobs file gives and the file's stem."""

    @property
    def ref(self) -> str: ...

    @property
    def stem(self) -> str: ...


@dataclasses.dataclass(frozen=True)
class Template:
    """A parsed name template and the key that gives it.

    ``parts`` are literal text and fields: ``("special", "scene" | "index")`` or ``("key", path)``.
    """

    parts: tuple[Any, ...]
    where: str




def parse_template(reader: Reader, text: Any, where: str) -> Template:
    """Split a name template into literal text and fields."""
    if not isinstance(text, str) or not text:
        raise reader.error(where, "expected a name template such as \"{scene}-{index}\"", text)
    parts: list[Any] = []
    rest = text
    while rest:
        literal, brace, rest = rest.partition("{")
        if "}" in literal:
            raise reader.error(where, "unbalanced '}' in the name template", text)
        _check_literal(reader, literal, text, where)
        if literal:
            parts.append(literal)
        if not brace:
            break
        field, closing, rest = rest.partition("}")
        if not closing or "{" in field:
            raise reader.error(where, "unbalanced '{' in the name template", text)
        field = field.strip()
        parts.append(("special", field) if field in _SPECIAL_FIELDS else ("key", reader.key(field, where)))
    return Template(tuple(parts), where)


def _check_literal(reader: Reader, literal: str, template: str, where: str) -> None:
    if "/" in literal or "\\" in literal or ".." in literal or literal.startswith("~"):
        raise reader.error(where, "the name template would leave OUTDIR (no '/', '\\' or '..')", template)
    bad = _UNSAFE_RUN.search(literal)
    if bad:
        raise reader.error(where, f"the name template has {bad.group(0)!r}: use letters, digits, '.', '_', '-' "
                           "and {placeholders}", template)


def sanitise(value: Any) -> str:
    """File-name-safe text for a value.

    ``4``, ``0.5``, ``-1``, ``true``; arrays joined by ``_``; runs of characters other than letters, digits,
    ``.``, ``_`` and ``-`` become ``_``; ``..`` becomes ``_``.

    Raises
    ------
    InputError
        For a value that is not a boolean, number, string or array of them (a table, a date).
    """
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, int):
        text = str(value)
    elif isinstance(value, float):
        text = str(int(value)) if value.is_integer() and abs(value) < 1e16 else repr(value)
    elif isinstance(value, (list, tuple)):
        text = "_".join(sanitise(v) for v in value)
    elif isinstance(value, str):
        text = value
    else:
        raise InputError(f"cannot write a {type(value).__name__} in a file name", value=value)
    text = _UNSAFE_RUN.sub("_", text)
    while ".." in text:
        text = text.replace("..", "_")
    return text


def _field_text(reader: Reader, template: Template, scene: _Scene, part: tuple[str, Any], doc: dict[str, Any],
                index: int, width: int) -> str:
    """The text one template field stands for in job ``index``."""
    if part == ("special", "scene"):
        return sanitise(scene.stem)
    if part == ("special", "index"):
        return str(index).zfill(width)
    field = f"{{{format_key(part[1])}}}"
    try:
        value = lookup_key(doc, part[1])
    except KeyError:
        raise reader.error(template.where, f"{field}: job {index} (scene {scene.ref!r}) has no "
                           "such key") from None
    try:
        return sanitise(value)
    except InputError as error:
        raise reader.error(template.where, f"{field}: {error.reason}", error.value) from None


def job_name(reader: Reader, template: Template, scene: _Scene, doc: dict[str, Any], index: int,
             width: int) -> str:
    """The name of job ``index``: ``template`` filled in from the job's scene document ``doc`` and scene file.

    ``width`` is the number of digits of the batch's indices (``{index}`` is zero-padded to it).
    """
    name = "".join(part if isinstance(part, str) else _field_text(reader, template, scene, part, doc, index, width)
                   for part in template.parts)
    if not PLAIN_NAME.fullmatch(name) or ".." in name or len(name) > _MAX_NAME:
        raise reader.error(template.where, f"job {index} would be named {name!r}: a name must start "
                           f"with a letter or digit, use only letters, digits, '.', '_', '-' and be at most "
                           f"{_MAX_NAME} characters")
    return name
