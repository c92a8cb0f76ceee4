"""Projects: the ``shaderbench.toml`` manifest as a typed, validated description (pure Python).

Only the standard library is imported here, so that ``shaderbench check`` starts fast.
"""

from shaderbench.project.manifest import (
    MANIFEST_KEYS,
    MANIFEST_NAME,
    MESH_TRANSFORMS,
    MESH_UP_AXES,
    PRIMITIVES,
    SYSTEM_UNIFORMS,
    CameraSpec,
    ExportSpec,
    Manifest,
    MeshSpec,
    ModelTransform,
    ParamSpec,
    RenderOptions,
    Shaders,
    TextureSpec,
    UniformSpec,
    UniformValue,
    ViewSpec,
    find_manifest,
    load_manifest,
    save_uniform_values,
    shortest_float32,
)

__all__ = [
    "MANIFEST_KEYS",
    "MANIFEST_NAME",
    "MESH_TRANSFORMS",
    "MESH_UP_AXES",
    "PRIMITIVES",
    "SYSTEM_UNIFORMS",
    "CameraSpec",
    "ExportSpec",
    "Manifest",
    "MeshSpec",
    "ModelTransform",
    "ParamSpec",
    "RenderOptions",
    "Shaders",
    "TextureSpec",
    "UniformSpec",
    "UniformValue",
    "ViewSpec",
    "find_manifest",
    "load_manifest",
    "save_uniform_values",
    "shortest_float32",
]
