"""Driver info logs → RawDiagnostic (pure; one live check against Mesa llvmpipe at the end).

The Mesa texts below are exactly what moderngl 5.13 raised on Mesa 22.3.6 llvmpipe (EGL).
The other vendors' logs are written in those drivers' formats.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from shaderbench.glsl.diagnostics import RawDiagnostic, map_raw
from shaderbench.glsl.linemap import LineMap, SourceLocation
from shaderbench.glsl.logparse import (
    parse_log,
    parse_moderngl_error,
    split_moderngl_error,
    strip_wrapper,
)

# --- real Mesa llvmpipe messages, as moderngl raised them ----------------------------------

MESA_MULTI = (
    "GLSL Compiler failed\n\nfragment_shader\n===============\n"
    "0:3(36): error: `foo' undeclared\n"
    "0:3(24): error: operands to arithmetic operators must be numeric\n"
    "0:3(51): warning: `c' used uninitialized\n\n"
)
MESA_EXTENSION = (
    "GLSL Compiler failed\n\nfragment_shader\n===============\n"
    "0:2(12): warning: extension `GL_FOO' unsupported in fragment shader\n"
    "0:3(12): error: extension `GL_BAR' unsupported in fragment shader\n\n"
)
MESA_VERSION_999 = (
    "GLSL Compiler failed\n\nfragment_shader\n===============\n"
    "0:1(10): error: GLSL 9.99 is not supported. Supported versions are: 1.10, 1.20, 1.30,"
    " 1.40, 1.50, 3.30, 4.00, 4.10, 4.20, 4.30, 4.40, 4.50, 1.00 ES, 3.00 ES, 3.10 ES,"
    " and 3.20 ES\n\n"
)
MESA_ERROR_DIRECTIVE = (
    "GLSL Compiler failed\n\nfragment_shader\n===============\n"
    "0:2(1): preprocessor error: #error boom\n\n"
)
MESA_UNTERMINATED_IF = (
    "GLSL Compiler failed\n\nfragment_shader\n===============\n"
    "0:2(6): preprocessor error: Unterminated #if\n\n\n"
)
MESA_PREPROCESSOR_PAIR = (
    "GLSL Compiler failed\n\nfragment_shader\n===============\n"
    "0:4(9): preprocessor error: Redefinition of macro A\n\n"
    "0:5(1): preprocessor error: Illegal non-directive after #\n\n"
)
MESA_VERTEX_SYNTAX = (
    "GLSL Compiler failed\n\nvertex_shader\n=============\n"
    "0:4(38): error: syntax error, unexpected NEW_IDENTIFIER, expecting ',' or ';'\n\n"
)
MESA_CANDIDATES = (
    "GLSL Compiler failed\n\nfragment_shader\n===============\n"
    "0:4(73): error: no matching function for call to `max(int, vec3)'; candidates are:\n"
    "0:4(73): error:    float max(float, float)\n"
    "0:4(73): error:    vec2 max(vec2, float)\n"
    "0:4(73): error:    vec3 max(vec3, float)\n\n"
)
MESA_LINK_VARYING = (
    "GLSL Linker failed\n\nProgram\n=======\n"
    "error: vertex shader output `v_normal' declared as type `vec3', but fragment shader"
    " input declared as type `vec4'\n\n"
)
MESA_LINK_NO_MAIN = (
    "GLSL Linker failed\n\nProgram\n=======\nerror: fragment shader lacks `main'\n\n"
)
MESA_LINK_OUTPUTS = (
    "GLSL Linker failed\n\nProgram\n=======\n"
    "error: overlapping component is assigned to fragment shader outputs a and b"
    " (component=0)\n\n"
)
MESA_COMPUTE = (
    "GLSL Compiler failed\n\ncompute_shader\n==============\n0:3(23): error: `y' undeclared\n\n"
)
MESA_COMPUTE_LINK = (
    "GLSL Linker failed\n\nProgram\n=======\n"
    "error: compute shader must contain a fixed or a variable local group size\n\n"
)


def raw(severity: str, message: str, line=None, column=None, source=None) -> RawDiagnostic:
    return RawDiagnostic(severity, message, line, column, source)


# --- Mesa -----------------------------------------------------------------------------------


def test_mesa_several_errors_and_a_warning():
    assert parse_log(MESA_MULTI) == [
        raw("error", "`foo' undeclared", 3, 36, 0),
        raw("error", "operands to arithmetic operators must be numeric", 3, 24, 0),
        raw("warning", "`c' used uninitialized", 3, 51, 0),
    ]


def test_mesa_extension_warning_then_error():
    assert parse_log(MESA_EXTENSION) == [
        raw("warning", "extension `GL_FOO' unsupported in fragment shader", 2, 12, 0),
        raw("error", "extension `GL_BAR' unsupported in fragment shader", 3, 12, 0),
    ]


def test_mesa_bad_version_has_line_and_column():
    (d,) = parse_log(MESA_VERSION_999)
    assert (d.severity, d.line, d.column, d.source) == ("error", 1, 10, 0)
    assert d.message.startswith("GLSL 9.99 is not supported. Supported versions are: 1.10,")
    assert d.message.endswith("3.10 ES, and 3.20 ES")


@pytest.mark.parametrize(
    ("log", "expected"),
    [
        (MESA_ERROR_DIRECTIVE, [raw("error", "#error boom", 2, 1, 0)]),
        (MESA_UNTERMINATED_IF, [raw("error", "Unterminated #if", 2, 6, 0)]),
        (
            MESA_PREPROCESSOR_PAIR,
            [
                raw("error", "Redefinition of macro A", 4, 9, 0),
                raw("error", "Illegal non-directive after #", 5, 1, 0),
            ],
        ),
    ],
)
def test_mesa_preprocessor_errors(log, expected):
    assert parse_log(log) == expected


def test_mesa_overload_candidates_are_notes():
    diags = parse_log(MESA_CANDIDATES)
    assert [d.severity for d in diags] == ["error", "note", "note", "note"]
    assert diags[0].message == "no matching function for call to `max(int, vec3)'; candidates are:"
    assert diags[1] == raw("note", "float max(float, float)", 4, 73, 0)
    assert diags[3].message == "vec3 max(vec3, float)"


@pytest.mark.parametrize(
    ("log", "message"),
    [
        (
            MESA_LINK_VARYING,
            "vertex shader output `v_normal' declared as type `vec3', but fragment shader input"
            " declared as type `vec4'",
        ),
        (MESA_LINK_NO_MAIN, "fragment shader lacks `main'"),
        (
            MESA_LINK_OUTPUTS,
            "overlapping component is assigned to fragment shader outputs a and b (component=0)",
        ),
        (
            MESA_COMPUTE_LINK,
            "compute shader must contain a fixed or a variable local group size",
        ),
        ("error: linking with uncompiled/unspecialized shader\n", None),
    ],
)
def test_link_errors_have_no_line(log, message):
    (d,) = parse_log(log)
    assert d.line is None and d.column is None and d.source is None
    assert d.severity == "error"
    assert d.message == (message or "linking with uncompiled/unspecialized shader")


def test_unlocated_severity_comes_from_the_text():
    log = (
        "warning: fragment shader output `extra' is never written\n"
        "error: fragment shader lacks `main'\n"
    )
    assert parse_log(log) == [
        raw("warning", "fragment shader output `extra' is never written"),
        raw("error", "fragment shader lacks `main'"),
    ]


# --- NVIDIA ---------------------------------------------------------------------------------


def test_nvidia_compile_log():
    log = (
        '0(7) : error C1008: undefined variable "foo"\n'
        "0(12) : error C0000: syntax error, unexpected '}', expecting ',' or ';' at token \"}\"\n"
        '0(3) : warning C7050: "c" might be used before being initialized\n'
    )
    assert parse_log(log) == [
        raw("error", 'C1008: undefined variable "foo"', 7, None, 0),
        raw(
            "error",
            "C0000: syntax error, unexpected '}', expecting ',' or ';' at token \"}\"",
            12,
            None,
            0,
        ),
        raw("warning", 'C7050: "c" might be used before being initialized', 3, None, 0),
    ]


def test_nvidia_link_log_with_stage_headings():
    log = (
        "Vertex info\n-----------\n(0) : error C5145: must write to gl_Position\n\n"
        "Fragment info\n-------------\n"
        "0(4) : warning C7533: global variable gl_FragColor is deprecated after version 120\n"
    )
    assert parse_log(log) == [
        raw("error", "C5145: must write to gl_Position"),
        raw(
            "warning",
            "C7533: global variable gl_FragColor is deprecated after version 120",
            4,
            None,
            0,
        ),
    ]


def test_nvidia_unlocated_error_with_code():
    assert parse_log("error C5145: must write to gl_Position\n") == [
        raw("error", "C5145: must write to gl_Position")
    ]


def test_nvidia_named_source_from_line_directive():
    (d,) = parse_log('light.glsl(14) : error C1503: undefined variable "n"\n')
    assert (d.source, d.line, d.message) == ("light.glsl", 14, 'C1503: undefined variable "n"')


# --- AMD / Intel / Apple --------------------------------------------------------------------


def test_amd_log_drops_only_the_summary():
    log = (
        "Fragment shader failed to compile with the following errors:\n"
        "ERROR: 0:3: error(#143) Undeclared identifier: foo\n"
        "WARNING: 0:5: warning(#402) Implicit truncation of vector from size: 4 to size: 3\n"
        "ERROR: error(#273) 1 compilation errors.  No code generated\n"
    )
    assert parse_log(log) == [
        raw("note", "Fragment shader failed to compile with the following errors:"),
        raw("error", "error(#143) Undeclared identifier: foo", 3, None, 0),
        raw(
            "warning",
            "warning(#402) Implicit truncation of vector from size: 4 to size: 3",
            5,
            None,
            0,
        ),
    ]


def test_intel_windows_log():
    log = (
        "ERROR: 0:12: 'foo' : undeclared identifier\n"
        "ERROR: 0:12: '' : compilation terminated\n"
        "ERROR: 2 compilation errors.  No code generated.\n\n"
    )
    assert parse_log(log) == [
        raw("error", "'foo' : undeclared identifier", 12, None, 0),
        raw("error", "'' : compilation terminated", 12, None, 0),
    ]


def test_apple_log_with_columns_and_warnings():
    log = (
        "WARNING: 0:3: Overflow in implicit constant conversion, minimum range for lowp float"
        " is (-2,2)\n"
        "ERROR: 0:5:17: Use of undeclared identifier 'foo'\n"
    )
    assert parse_log(log) == [
        raw(
            "warning",
            "Overflow in implicit constant conversion, minimum range for lowp float is (-2,2)",
            3,
            None,
            0,
        ),
        raw("error", "Use of undeclared identifier 'foo'", 5, 17, 0),
    ]


def test_only_the_compilation_errors_summary_is_dropped():
    log = "ERROR: 0:2: '2 compilation errors' : reserved word\nERROR: 1 compilation error.\n"
    assert parse_log(log) == [raw("error", "'2 compilation errors' : reserved word", 2, None, 0)]


@pytest.mark.parametrize(
    "log",
    [
        "ERROR: 3 compilation errors.  No code generated.\n",
        "Fragment shader failed to compile.\nERROR: 3 compilation errors.  No code generated.\n",
    ],
)
def test_a_summary_alone_is_still_reported(log):
    assert parse_log(log) == [raw("error", log.strip())]


# --- glslang --------------------------------------------------------------------------------


def test_glslang_file_names_and_columns():
    log = (
        "shader.frag\n"
        "ERROR: shader.frag:12: 'foo' : undeclared identifier \n"
        "ERROR: shader.frag:12:20: 'assign' :  cannot convert from ' temp 3-component vector"
        " of float' to ' temp 4-component vector of float'\n"
        "WARNING: 0:1: '#extension' : extension not supported: GL_FOO\n"
        "ERROR: C:\\shaders\\lit.frag:7: '' : compilation terminated \n"
        "ERROR: 3 compilation errors.  No code generated.\n"
    )
    diags = parse_log(log)
    assert diags[0] == raw("note", "shader.frag")  # glslang names the file first
    assert diags[1] == raw("error", "'foo' : undeclared identifier", 12, None, "shader.frag")
    assert (diags[2].line, diags[2].column, diags[2].source) == (12, 20, "shader.frag")
    assert diags[2].message.startswith("'assign' :  cannot convert from")
    assert diags[3] == raw("warning", "'#extension' : extension not supported: GL_FOO", 1, None, 0)
    assert diags[4] == raw("error", "'' : compilation terminated", 7, None, "C:\\shaders\\lit.frag")
    assert len(diags) == 5


def test_glslang_link_error_has_no_line():
    log = (
        "ERROR: Linking fragment stage: Missing entry point: Each stage requires one entry point\n"
    )
    assert parse_log(log) == [
        raw(
            "error",
            "Linking fragment stage: Missing entry point: Each stage requires one entry point",
        )
    ]


# --- source strings, line 0 -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("line", "expected"),
    [
        ("1:12(5): error: `x' undeclared", raw("error", "`x' undeclared", 12, 5, 1)),
        (
            '2(7) : error C1008: undefined variable "x"',
            raw("error", 'C1008: undefined variable "x"', 7, None, 2),
        ),
        (
            "ERROR: 3:4: 'x' : undeclared identifier",
            raw("error", "'x' : undeclared identifier", 4, None, 3),
        ),
        (
            "ERROR: 3:4:9: 'x' : undeclared identifier",
            raw("error", "'x' : undeclared identifier", 4, 9, 3),
        ),
    ],
)
def test_source_string_indices_are_ints(line, expected):
    assert parse_log(line + "\n") == [expected]


def test_a_bare_severity_keeps_its_text():
    assert parse_log("ERROR:\n") == [raw("error", "ERROR:")]


def test_line_zero_means_no_line():
    (d,) = parse_log("0:0(0): error: unexpected end of file\n")
    assert (d.line, d.column, d.source) == (None, None, 0)


# --- continuation lines, unrecognised logs --------------------------------------------------


def test_wrapped_and_indented_lines_join_the_message_above():
    log = (
        "ERROR: 0:7: 'texture' : no matching overloaded function found\n"
        "    (using implicit conversion)\n"
        "ERROR: 0:9: 'f_color' : l-value required\n"
        "\tcannot assign to an input   variable\n"
        "  error: candidate was vec4\n"
        "0:10(2): error: `q' undeclared\n"
    )
    assert parse_log(log) == [
        raw(
            "error",
            "'texture' : no matching overloaded function found (using implicit conversion)",
            7,
            None,
            0,
        ),
        raw(
            "error",
            "'f_color' : l-value required cannot assign to an input variable error: candidate"
            " was vec4",
            9,
            None,
            0,
        ),
        raw("error", "`q' undeclared", 10, 2, 0),
    ]


def test_unindented_unmatched_line_continues_the_message():
    log = "0(5) : error C1102: incompatible type for parameter #1\nin call to texture\n"
    assert parse_log(log) == [
        raw("error", "C1102: incompatible type for parameter #1 in call to texture", 5, None, 0)
    ]


def test_text_after_a_blank_line_is_kept_as_a_note():
    log = "0:3(1): error: `x' undeclared\n\nCompilation aborted.\n"
    assert parse_log(log) == [
        raw("error", "`x' undeclared", 3, 1, 0),
        raw("note", "Compilation aborted."),
    ]


def test_wrapper_lines_are_not_continuations():
    log = "0:3(1): error: `x' undeclared\nGLSL Linker failed\nProgram\n=======\nerror: boom\n"
    assert parse_log(log) == [raw("error", "`x' undeclared", 3, 1, 0), raw("error", "boom")]


def test_unrecognised_log_is_returned_whole():
    log = "\n  Internal compiler failure\n  at pass 3 (register allocation)\n\n"
    assert parse_log(log) == [
        raw("error", "Internal compiler failure\n  at pass 3 (register allocation)")
    ]


@pytest.mark.parametrize("log", ["", "   ", "\n\n\t\n"])
def test_blank_log_gives_nothing(log):
    assert parse_log(log) == []


def test_wrapper_without_a_log_still_reports_the_failure():
    assert parse_log("GLSL Linker failed\n\nProgram\n=======\n\n") == [
        raw("error", "GLSL Linker failed (the driver gave no log)")
    ]


# --- moderngl's wrapper ---------------------------------------------------------------------


def test_split_compile_error():
    assert split_moderngl_error(MESA_VERTEX_SYNTAX) == [
        (
            "vertex",
            "0:4(38): error: syntax error, unexpected NEW_IDENTIFIER, expecting ',' or ';'",
        )
    ]


def test_split_keeps_inner_blank_lines():
    assert split_moderngl_error(MESA_PREPROCESSOR_PAIR) == [
        (
            "fragment",
            "0:4(9): preprocessor error: Redefinition of macro A\n\n"
            "0:5(1): preprocessor error: Illegal non-directive after #",
        )
    ]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (MESA_LINK_NO_MAIN, [("link", "error: fragment shader lacks `main'")]),
        # moderngl before 5.8: no title, the log right after the banner
        (
            "GLSL Linker failed\nerror: fragment shader lacks `main'",
            [("link", "error: fragment shader lacks `main'")],
        ),
        (MESA_COMPUTE, [("compute", "0:3(23): error: `y' undeclared")]),
        (
            "GLSL Compiler failed\n\nComputeShader\n=============\n0:1(1): error: x\n",
            [("compute", "0:1(1): error: x")],
        ),
        ("GLSL Linker failed\n\nComputeShader\n=============\nerror: x\n", [("link", "error: x")]),
        ("GLSL Linker failed\n\nProgram\n=======\n\n", [("link", "")]),
        ("0:1(1): error: x\n", [(None, "0:1(1): error: x")]),
        ("", []),
    ],
)
def test_split_stages(text, expected):
    assert split_moderngl_error(text) == expected


def test_split_several_sections():
    text = (
        "GLSL Compiler failed\n\nvertex_shader\n=============\n0:2(29): error: `bar' undeclared\n\n"
        "geometry_shader\n===============\n0:4(28): error: syntax error\n\n"
        "GLSL Compiler failed\n\ntess_control_shader\n===================\n0:1(1): error: a\n\n"
        "GLSL Compiler failed\n\ntess_evaluation_shader\n======================\n0:1(2): error: b\n"
        "GLSL Linker failed\n\nProgram\n=======\nerror: linking with uncompiled/unspecialized"
        " shader\n"
    )
    assert split_moderngl_error(text) == [
        ("vertex", "0:2(29): error: `bar' undeclared"),
        ("geometry", "0:4(28): error: syntax error"),
        ("tess_control", "0:1(1): error: a"),
        ("tess_evaluation", "0:1(2): error: b"),
        ("link", "error: linking with uncompiled/unspecialized shader"),
    ]


def test_strip_wrapper():
    assert strip_wrapper(MESA_ERROR_DIRECTIVE) == (
        "fragment",
        "0:2(1): preprocessor error: #error boom",
    )
    assert strip_wrapper(MESA_LINK_NO_MAIN) == ("link", "error: fragment shader lacks `main'")
    assert strip_wrapper("no wrapper here") == (None, "no wrapper here")
    both = MESA_VERTEX_SYNTAX + MESA_ERROR_DIRECTIVE
    assert strip_wrapper(both) == (
        None,
        "0:4(38): error: syntax error, unexpected NEW_IDENTIFIER, expecting ',' or ';'\n\n"
        "0:2(1): preprocessor error: #error boom",
    )


def test_parse_moderngl_error():
    assert parse_moderngl_error(MESA_MULTI + MESA_LINK_VARYING) == [
        ("fragment", parse_log(MESA_MULTI)),
        ("link", parse_log(MESA_LINK_VARYING)),
    ]
    assert parse_moderngl_error("GLSL Linker failed\n\nProgram\n=======\n") == [
        ("link", [raw("error", "linking failed and the driver gave no log")])
    ]


# --- through the line map -------------------------------------------------------------------


def test_parsed_log_maps_through_a_two_file_line_map(tmp_path: Path):
    main = tmp_path / "phong.frag"
    light = tmp_path / "include" / "light.glsl"
    light.parent.mkdir()
    main.write_text(
        '#version 330 core\n#include "include/light.glsl"\nout vec4 f_color;\n'
        "void main() { vec4 c = vec3(1.0) + foo; f_color = c; }\n"
    )
    light.write_text(
        "// light helpers\nfloat lambert(vec3 n, vec3 l) { return max(-dot(n, l), q); }\n"
    )
    # Generated text: 1 phong:1, 2 injected #define, 3-4 light:1-2, 5-6 phong:3-4.
    line_map = LineMap(
        [
            SourceLocation(main, 1),
            None,
            SourceLocation(light, 1),
            SourceLocation(light, 2),
            SourceLocation(main, 3),
            SourceLocation(main, 4),
        ]
    )
    log = (
        "GLSL Compiler failed\n\nfragment_shader\n===============\n"
        "0:4(56): error: `q' undeclared\n"
        "0:6(36): error: `foo' undeclared\n"
        "0:2(1): warning: macro `SB_VIEWS' redefined\n"
    )
    ((stage, text),) = split_moderngl_error(log)
    diags = map_raw(parse_log(text), line_map, stage=stage)
    assert [(d.file, d.line, d.column, d.severity) for d in diags] == [
        (light, 2, 56, "error"),
        (main, 4, 36, "error"),
        (None, None, None, "warning"),
    ]
    assert diags[0].message == "`q' undeclared"
    assert diags[0].source_line == "float lambert(vec3 n, vec3 l) { return max(-dot(n, l), q); }"
    assert diags[1].source_line.startswith("void main() { vec4 c")
    assert diags[2].message == "macro `SB_VIEWS' redefined (at generated line 2)"
    assert {d.stage for d in diags} == {"fragment"}


# --- the live driver ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def gl_ctx():
    moderngl = pytest.importorskip("moderngl")
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=330)
    except Exception as exc:  # no EGL/GL on this machine
        pytest.skip(f"no OpenGL 3.3 context through EGL: {exc}")
    yield ctx
    ctx.release()


@pytest.mark.gl
def test_live_driver_messages_parse(gl_ctx):
    import moderngl

    vs = (
        "#version 330 core\nin vec3 in_position;\nout vec3 v_normal;\n"
        "void main() { v_normal = in_position; gl_Position = vec4(in_position, 1.0); }\n"
    )
    broken_fs = "#version 330 core\nout vec4 f_color;\nvoid main() { f_color = vec4(foo); }\n"
    with pytest.raises(moderngl.Error) as info:
        gl_ctx.program(vertex_shader=vs, fragment_shader=broken_fs)
    ((stage, diags),) = parse_moderngl_error(str(info.value))
    assert stage == "fragment"
    assert diags[0].severity == "error" and diags[0].line == 3
    assert "foo" in diags[0].message
    assert all(d.line is not None for d in diags)

    mismatched_fs = (
        "#version 330 core\nin vec4 v_normal;\nout vec4 f_color;\n"
        "void main() { f_color = v_normal; }\n"
    )
    with pytest.raises(moderngl.Error) as info:
        gl_ctx.program(vertex_shader=vs, fragment_shader=mismatched_fs)
    ((stage, diags),) = parse_moderngl_error(str(info.value))
    assert stage == "link"
    assert len(diags) == 1 and diags[0].line is None and diags[0].severity == "error"
    assert "v_normal" in diags[0].message
    assert gl_ctx.error == "GL_NO_ERROR"
