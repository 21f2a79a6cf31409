"""Kept so that ``phonglab.materials.GL_MATERIALS`` (documented) keeps importing.

The code is `phonglab.model.materials`.
"""

from .model.materials import GL_MATERIALS, GL_SHININESS_MAX, Material

__all__ = ["GL_MATERIALS", "GL_SHININESS_MAX", "Material"]
