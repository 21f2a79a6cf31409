"""Wavefront MTL materials read at full precision, and the OBJ statements that use them.

An MTL file holds the Phong model's parameters: ``Ka``, ``Kd``, ``Ks`` (R_a, R_d, R_s), ``Ns`` (σ), ``Ke``
(emission) and ``illum``. trimesh rounds ``Ka``/``Kd``/``Ks`` to 8 bits (0.75164 becomes 192/255), so phonglab
reads MTL files itself; the geometry of an OBJ still goes through trimesh. Every error is an `InputError` whose
``source`` is ``FILE:LINE`` and whose key is the statement (``cubes.mtl:7: Kd: expected 1 or 3 numbers, got
'0.5 x 0.5'``).

``illum`` selects the terms (the MTL specification's models 0, 1 and 2):

- 0: colour only: ``Kd`` (plus ``Ke``) as emission, unlit;
- 1: ambient + diffuse (``Ka``, ``Kd``) and ``Ke``;
- 2: ambient + diffuse + specular (``Ks``, ``Ns``) and ``Ke``;
- 3 to 10 (reflection, refraction, glass, shadow matte: beyond a local model) render as 2, with one warning
  naming the file and line.

A material without ``illum`` is illum 2. A colour statement left out is black, ``Ns`` left out is 0.
Statements for what phonglab does not model (transparency ``d``/``Tr``/``Tf``, ``Ni``, ``sharpness``, texture
maps, the PBR extension) are accepted and ignored; any other statement is an error.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError
from ..io.files import read_limited

__all__ = ["IGNORED_STATEMENTS", "ILLUM_MODELS", "MtlMaterial", "ObjMaterials", "obj_materials", "read_mtl"]

ILLUM_MODELS = {0: "colour only", 1: "ambient + diffuse", 2: "ambient + diffuse + specular"}
"""The ``illum`` values rendered as the MTL specification defines them."""

_BEYOND_LOCAL = {3: "reflection", 4: "glass", 5: "Fresnel reflection", 6: "refraction",
                 7: "Fresnel refraction", 8: "reflection", 9: "glass", 10: "shadow matte"}
"""``illum`` values a local model cannot render, each rendered as illum 2, with their meaning."""

IGNORED_STATEMENTS = frozenset({
    "d", "tr", "tf", "ni", "sharpness", "map_ka", "map_kd", "map_ks", "map_ke", "map_ns", "map_d", "map_bump",
    "bump", "disp", "decal", "refl", "norm", "pr", "pm", "ps", "pc", "pcr", "aniso", "anisor", "map_pr",
    "map_pm", "map_ps",
})
"""MTL statements (lower case) that are read and ignored: phonglab models no transparency or textures."""

_COLOURS = {"ka": "ambient", "kd": "diffuse", "ks": "specular", "ke": "emission"}
"""The colour statements (lower case) and the `MtlMaterial` field each sets."""

_STATEMENTS = {"ka": "Ka", "kd": "Kd", "ks": "Ks", "ke": "Ke", "ns": "Ns", "illum": "illum"}
"""The statements phonglab reads (lower case) and their names in `MtlMaterial.lines`."""

_TERM_STATEMENTS = {"ambient": "Ka", "diffuse": "Kd", "specular": "Ks", "emission": "Ke", "shininess": "Ns"}
"""The statement that gives each Phong term."""

_Triple = tuple[float, float, float]
_BLACK: _Triple = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class MtlMaterial:
    """One ``newmtl`` block of an MTL file, its numbers as written.

    Parameters
    ----------
    name
        The ``newmtl`` name.
    ambient, diffuse, specular, emission
        ``Ka``, ``Kd``, ``Ks``, ``Ke``: linear RGB, black where left out.
    shininess
        ``Ns``, the specular exponent σ (dimensionless), 0 where left out.
    illum
        The illumination model, 0 to 10; 2 where left out.
    source
        The MTL file as named in messages.
    lines
        The line each statement (``"newmtl"``, ``"Kd"``, …, as written) was read from.
    """

    name: str
    ambient: _Triple = _BLACK
    diffuse: _Triple = _BLACK
    specular: _Triple = _BLACK
    emission: _Triple = _BLACK
    shininess: float = 0.0
    illum: int = 2
    source: str = field(default="", compare=False)
    lines: dict[str, int] = field(default_factory=dict, compare=False)

    def terms(self) -> dict[str, _Triple | float]:
        """The Phong material terms ``illum`` selects.

        Returns
        -------
        dict
            ``ambient``, ``diffuse``, ``specular``, ``emission`` (linear RGB triples) and ``shininess``.
        """
        illum = 2 if self.illum in _BEYOND_LOCAL else self.illum
        if illum == 0:
            emission = tuple(d + e for d, e in zip(self.diffuse, self.emission, strict=True))
            return {"ambient": _BLACK, "diffuse": _BLACK, "specular": _BLACK, "emission": emission,
                    "shininess": 0.0}
        return {"ambient": self.ambient, "diffuse": self.diffuse,
                "specular": self.specular if illum == 2 else _BLACK, "emission": self.emission,
                "shininess": self.shininess if illum == 2 else 0.0}

    def statement(self, term: str) -> str:
        """The statement that gives the `terms` entry ``term`` (``"Kd"`` for ``"diffuse"``; ``"newmtl"`` else)."""
        if self.illum == 0 and term == "emission":
            return "Kd"
        return _TERM_STATEMENTS.get(term, "newmtl")

    def location(self, term: str = "") -> str:
        """``FILE:LINE`` of `statement` ``(term)``, or of ``newmtl`` where the file leaves it out."""
        return f"{self.source}:{self.lines.get(self.statement(term), self.lines.get('newmtl', 0))}"


def _numbers(words: list[str], statement: str, where: str) -> list[float]:
    """The finite numbers ``words`` hold, or `InputError` at ``where`` keyed ``statement``."""
    try:
        values = [float(word) for word in words]
    except ValueError:
        values = []
    if not values or not all(math.isfinite(v) for v in values):
        raise InputError("expected finite numbers", key=statement, value=" ".join(words), source=where)
    return values


def _colour(words: list[str], statement: str, where: str) -> _Triple:
    """``Kd r [g b]``: one number is a grey (the specification's rule); ``spectral`` and ``xyz`` are refused."""
    if words and words[0].lower() in ("spectral", "xyz"):
        raise InputError(f"'{statement} {words[0]}' is not supported: give linear RGB numbers", key=statement,
                         value=" ".join(words), source=where)
    values = _numbers(words, statement, where)
    if len(values) not in (1, 3):
        raise InputError("expected 1 or 3 numbers", key=statement, value=" ".join(words), source=where)
    r, g, b = values * 3 if len(values) == 1 else values
    return (r, g, b)


def _illum(words: list[str], where: str) -> int:
    """``illum n``, 0 to 10; 3 to 10 with a warning that they render as 2."""
    text = " ".join(words)
    if len(words) != 1 or not words[0].isdigit() or int(words[0]) > 10:
        raise InputError("expected an illumination model 0 to 10", key="illum", value=text, source=where)
    illum = int(words[0])
    if illum in _BEYOND_LOCAL:
        warnings.warn(f"{where}: illum {illum} ({_BEYOND_LOCAL[illum]}) is rendered as illum 2 "
                      f"({ILLUM_MODELS[2]}): phonglab evaluates a local model", stacklevel=2)
    return illum


def _statements(text: str):
    """Yield ``(line number, statement as written, words)`` of each non-blank, non-comment line."""
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split("#", 1)[0].split()
        if words:
            yield number, words[0], words[1:]


def read_mtl(path: str | os.PathLike[str], source: str | None = None) -> dict[str, MtlMaterial]:
    """Read an MTL file's materials at full precision.

    Parameters
    ----------
    path
        The MTL file.
    source
        The file as messages name it (default: ``path`` as given).

    Returns
    -------
    dict
        ``newmtl`` name → `MtlMaterial`, in file order.

    Raises
    ------
    InputError
        With ``source="FILE:LINE"``, keyed by the statement: a bad number, an unknown statement, a statement
        before the first ``newmtl``, a material defined twice, or a file that is missing, not text or not
        a regular file (no line then).
    """
    source = os.fspath(path) if source is None else source
    try:
        text = read_limited(path, "MTL", InputError).decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError("not a UTF-8 text file", source=source) from None
    except InputError as error:  # read_limited's one line names the path itself
        raise InputError(str(error).removeprefix(f"{os.fspath(path)}: "), source=source) from None
    blocks: list[tuple[str, dict[str, object], dict[str, int]]] = []
    for number, statement, words in _statements(text):
        where = f"{source}:{number}"
        key = statement.lower()
        if key == "newmtl":
            name = " ".join(words)
            if not name:
                raise InputError("expected a material name", key=statement, source=where)
            if any(name == other for other, _, _ in blocks):
                raise InputError("material defined twice in this file", key=statement, value=name, source=where)
            blocks.append((name, {}, {"newmtl": number}))
            continue
        if key not in _STATEMENTS and key not in IGNORED_STATEMENTS:
            raise InputError("unknown MTL statement", key=statement, value=" ".join(words), source=where)
        if not blocks:
            raise InputError("statement before the first newmtl", key=statement, source=where)
        _, values, lines = blocks[-1]
        if key in _COLOURS:
            values[_COLOURS[key]] = _colour(words, statement, where)
        elif key == "ns":
            shininess = _numbers(words, statement, where)
            if len(shininess) != 1 or shininess[0] < 0.0:
                raise InputError("expected one number >= 0", key=statement, value=" ".join(words), source=where)
            values["shininess"] = shininess[0]
        elif key == "illum":
            values["illum"] = _illum(words, where)
        if key in _STATEMENTS:
            lines[_STATEMENTS[key]] = number
    return {name: MtlMaterial(name, source=source, lines=lines, **values)  # type: ignore[arg-type]
            for name, values, lines in blocks}


@dataclass(frozen=True)
class ObjMaterials:
    """The material statements of an OBJ file.

    Attributes
    ----------
    libraries
        ``(MTL file name as written, line)`` of each ``mtllib`` entry, in order.
    uses
        ``(material name, line)`` of each ``usemtl``, in order.
    """

    libraries: tuple[tuple[str, int], ...]
    uses: tuple[tuple[str, int], ...]

    def read_libraries(self, folder: Path, source: str) -> dict[str, MtlMaterial]:
        """Every material of the ``mtllib`` files, which resolve against ``folder``.

        Parameters
        ----------
        folder
            The OBJ file's folder.
        source
            The OBJ file as messages name it; its MTL files are named relative to it.

        Raises
        ------
        InputError
            As `read_mtl`; for a missing MTL file or a name two libraries define, at the OBJ's ``mtllib``
            line.
        """
        materials: dict[str, MtlMaterial] = {}
        for name, line in self.libraries:
            named = os.fspath(Path(source).parent / name)
            if not (folder / name).is_file():
                raise InputError("no such MTL file", key="mtllib", value=name, source=f"{source}:{line}")
            for material in read_mtl(folder / name, named).values():
                if material.name in materials:
                    raise InputError(f"material {material.name!r} is defined by "
                                     f"{materials[material.name].location()} too", key="mtllib", value=name,
                                     source=f"{source}:{line}")
                materials[material.name] = material
        return materials


def obj_materials(text: str) -> ObjMaterials:
    """The ``mtllib`` and ``usemtl`` statements of an OBJ file's ``text``."""
    libraries, uses = [], []
    for number, statement, words in _statements(text):
        if statement == "mtllib":
            libraries.extend((word, number) for word in words)
        elif statement == "usemtl" and words:
            uses.append((" ".join(words), number))
    return ObjMaterials(tuple(libraries), tuple(uses))
