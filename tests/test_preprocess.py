"""Preprocessing: includes, confinement, cycles, defines, #version and the line map (pure)."""

from __future__ import annotations

from pathlib import Path

import pytest

from shaderbench.glsl.linemap import SourceLocation
from shaderbench.glsl.preprocess import preprocess


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_include_expands_with_line_map(tmp_path):
    write(tmp_path / "lib" / "light.glsl", "// light\nfloat lambert(float x) {\n  return x;\n}\n")
    main = write(
        tmp_path / "a.frag",
        '#version 330 core\n#include "lib/light.glsl"\nout vec4 c;\nvoid main(){}\n',
    )
    p = preprocess(main, root=tmp_path)
    assert p.ok and p.version == 330
    lines = p.code.splitlines()
    assert lines[0] == "#version 330 core"
    assert lines[1] == "// light" and lines[2] == "float lambert(float x) {"
    lib = (tmp_path / "lib" / "light.glsl").resolve()
    assert p.line_map.lookup(2) == SourceLocation(lib, 1)
    assert p.line_map.lookup(4) == SourceLocation(lib, 3)
    assert p.line_map.lookup(6) == SourceLocation(main.resolve(), 3)
    assert len(p.line_map) == len(lines)
    assert p.files == [main.resolve(), lib]


def test_nested_includes_relative_to_including_file(tmp_path):
    write(tmp_path / "inc" / "b.glsl", '#include "c.glsl"\nfloat b;\n')
    write(tmp_path / "inc" / "c.glsl", "float c;\n")
    main = write(tmp_path / "m.frag", '#version 330 core\n#include "inc/b.glsl"\n')
    p = preprocess(main, root=tmp_path)
    assert p.ok
    assert p.code.splitlines()[1:3] == ["float c;", "float b;"]
    assert p.line_map.lookup(2) == SourceLocation((tmp_path / "inc" / "c.glsl").resolve(), 1)


def test_include_path_search(tmp_path):
    write(tmp_path / "shared" / "util.glsl", "float u;\n")
    main = write(tmp_path / "m.frag", '#version 330 core\n#include "util.glsl"\n')
    p = preprocess(main, root=tmp_path, include_paths=[tmp_path / "shared"])
    assert p.ok and "float u;" in p.code


def test_missing_include_is_a_diagnostic_at_the_include_line(tmp_path):
    main = write(tmp_path / "m.frag", '#version 330 core\n\n#include "nope.glsl"\nvoid main(){}\n')
    p = preprocess(main, root=tmp_path)
    assert not p.ok
    (d,) = p.diagnostics
    assert d.file == main.resolve() and d.line == 3 and d.column == 10
    assert "not found" in d.message and "nope.glsl" in d.message
    assert d.source_line == '#include "nope.glsl"'
    assert "void main(){}" in p.code  # the rest is still there


def test_include_cycle_is_a_diagnostic(tmp_path):
    write(tmp_path / "a.glsl", '#include "b.glsl"\n')
    write(tmp_path / "b.glsl", 'float x;\n#include "a.glsl"\n')
    main = write(tmp_path / "m.frag", '#version 330 core\n#include "a.glsl"\n')
    p = preprocess(main, root=tmp_path)
    (d,) = p.diagnostics
    assert "cycle" in d.message and "a.glsl -> b.glsl -> a.glsl" in d.message
    assert d.file == (tmp_path / "b.glsl").resolve() and d.line == 2


def test_self_include_is_a_cycle(tmp_path):
    main = write(tmp_path / "m.frag", '#version 330 core\n#include "m.frag"\n')
    (d,) = preprocess(main, root=tmp_path).diagnostics
    assert "cycle" in d.message


def test_include_outside_project_is_refused(tmp_path):
    outside = write(tmp_path / "secret.glsl", "float s;\n")
    main = write(tmp_path / "proj" / "m.frag", '#version 330 core\n#include "../secret.glsl"\n')
    p = preprocess(main, root=tmp_path / "proj")
    (d,) = p.diagnostics
    assert "outside the project folder" in d.message and str(outside.resolve()) in d.message
    assert "float s;" not in p.code


def test_pragma_once_and_included_version_dropped(tmp_path):
    write(tmp_path / "o.glsl", "#version 330 core\n#pragma once\nfloat o;\n")
    main = write(tmp_path / "m.frag", '#version 330 core\n#include "o.glsl"\n#include "o.glsl"\n')
    p = preprocess(main, root=tmp_path)
    assert p.ok
    assert p.code.count("float o;") == 1
    assert p.code.count("#version") == 1


def test_defines_after_version_and_extensions(tmp_path):
    main = write(
        tmp_path / "m.frag",
        "// header\n#version 330 core\n#extension GL_ARB_foo : enable\nvoid main(){}\n",
    )
    p = preprocess(main, root=tmp_path, defines={"BANDS": "4", "USE_RIM": "1"})
    lines = p.code.splitlines()
    assert lines[:5] == [
        "// header",
        "#version 330 core",
        "#extension GL_ARB_foo : enable",
        "#define BANDS 4",
        "#define USE_RIM 1",
    ]
    assert p.line_map.lookup(4) is None
    assert p.line_map.lookup(6) == SourceLocation(main.resolve(), 4)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("void main(){}\n", "#version must come first"),
        ("float x;\n#version 330 core\n", "#version must come first"),
        ("#version 120\nvoid main(){}\n", "too old"),
    ],
)
def test_version_checks(tmp_path, text, message):
    main = write(tmp_path / "m.frag", text)
    (d,) = preprocess(main, root=tmp_path).diagnostics
    assert message in d.message and d.file == main.resolve() and d.line == 1


def test_version_after_block_comment(tmp_path):
    main = write(tmp_path / "m.frag", "/* a\n   b */\n#version 410 core\n")
    p = preprocess(main, root=tmp_path)
    assert p.ok and p.version == 410


def test_include_in_comment_is_not_expanded(tmp_path):
    main = write(
        tmp_path / "m.frag", '#version 330 core\n// #include "x.glsl"\n/*\n#include "y"\n*/\n'
    )
    p = preprocess(main, root=tmp_path)
    assert p.ok


def test_read_hook_sees_unsaved_buffers(tmp_path):
    main = write(tmp_path / "m.frag", "#version 330 core\n")
    p = preprocess(main, root=tmp_path, read=lambda path: "#version 330 core\nfloat edited;\n")
    assert "float edited;" in p.code
