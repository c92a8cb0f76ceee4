"""GL type enums as GLSL type names (what moderngl reports as ``Uniform.gl_type``)."""

from __future__ import annotations

__all__ = ["GLSL_TYPES", "SAMPLER_TYPES", "glsl_type_name"]

GLSL_TYPES: dict[int, str] = {
    0x1406: "float",
    0x8B50: "vec2",
    0x8B51: "vec3",
    0x8B52: "vec4",
    0x1404: "int",
    0x8B53: "ivec2",
    0x8B54: "ivec3",
    0x8B55: "ivec4",
    0x1405: "uint",
    0x8DC6: "uvec2",
    0x8DC7: "uvec3",
    0x8DC8: "uvec4",
    0x8B56: "bool",
    0x8B57: "bvec2",
    0x8B58: "bvec3",
    0x8B59: "bvec4",
    0x8B5A: "mat2",
    0x8B5B: "mat3",
    0x8B5C: "mat4",
    0x140A: "double",
    0x8FFC: "dvec2",
    0x8FFD: "dvec3",
    0x8FFE: "dvec4",
    0x8B5E: "sampler2D",
    0x8B5F: "sampler3D",
    0x8B60: "samplerCube",
    0x8B62: "sampler2DShadow",
    0x8DC1: "sampler2DArray",
    0x8DCA: "isampler2D",
    0x8DD2: "usampler2D",
}

SAMPLER_TYPES = frozenset(n for n in GLSL_TYPES.values() if "sampler" in n)


def glsl_type_name(gl_type: int) -> str:
    return GLSL_TYPES.get(gl_type, f"0x{gl_type:04X}")
