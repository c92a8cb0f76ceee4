"""Parse GLSL compiler and linker info logs into :class:`RawDiagnostic` values.

Drivers write their logs in a handful of formats. Each line is tried against a small table
of vendor patterns (the idea of vispy's ``GlirShader._parse_error``)::

    Mesa            0:12(5): error: `foo' undeclared
                    0:2(1): preprocessor error: #error boom
    NVIDIA          0(12) : error C1008: undefined variable "foo"
    AMD/Intel/Apple ERROR: 0:12: 'foo' : undeclared identifier     (also 0:12:5:)
    glslang         ERROR: shader.frag:12:5: 'foo' : undeclared identifier
    no line         error: fragment shader lacks `main'            (link errors)
                    error C5145: must write to gl_Position

Line and column numbers stay as the driver wrote them (mapping them back to the user's
files is :func:`shaderbench.glsl.diagnostics.map_raw`'s job); a line or column of ``0``,
which drivers write when they know none, becomes ``None``.

moderngl wraps logs in its own text (``GLSL Compiler failed``, a ``fragment_shader`` title
and an underline). :func:`split_moderngl_error` takes such a message apart into
``(stage, log)`` pairs; :func:`parse_moderngl_error` also parses each log.
:func:`parse_log` skips those wrapper lines itself, so it can be given either.

Nothing the driver wrote is dropped, except the ``N compilation errors.  No code
generated.`` summary lines, which only count the other messages.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from shaderbench.glsl.diagnostics import RawDiagnostic

__all__ = [
    "STAGE_TITLES",
    "parse_log",
    "parse_moderngl_error",
    "split_moderngl_error",
    "strip_wrapper",
]

#: moderngl's section titles → shaderbench stage names. ``Program`` titles a link log.
STAGE_TITLES: dict[str, str] = {
    "vertex_shader": "vertex",
    "fragment_shader": "fragment",
    "geometry_shader": "geometry",
    "tess_control_shader": "tess_control",
    "tess_evaluation_shader": "tess_evaluation",
    "compute_shader": "compute",
    "task_shader": "task",
    "mesh_shader": "mesh",
    "ComputeShader": "compute",  # moderngl < 5.8 titled compute shaders this way
    "Program": "link",
}

_COMPILE_FAILED = "GLSL Compiler failed"
_LINK_FAILED = "GLSL Linker failed"

# Severity words drivers use, longest first so "fatal error" wins over "error".
_SEV = r"fatal error|internal error|unimplemented|error|warning|note|info"


@dataclass(frozen=True)
class _Format:
    """One vendor's line format. Groups: ``sev``, ``msg`` and optionally ``src``,
    ``line``, ``col``, ``code``."""

    name: str
    regex: re.Pattern[str]
    located: bool  # True when the format carries a line number


_FORMATS: tuple[_Format, ...] = (
    # Mesa (llvmpipe, radeonsi, iris, ...): 0:12(5): error: msg / preprocessor error: msg
    _Format(
        "mesa",
        re.compile(
            rf"^(?P<src>\d+):(?P<line>\d+)\((?P<col>\d+)\):\s*"
            rf"(?:preprocessor\s+)?(?P<sev>{_SEV}):(?P<msg>.*)$",
            re.IGNORECASE,
        ),
        located=True,
    ),
    # NVIDIA: 0(12) : error C0000: msg; "(0) : error C5145" in link logs; a #line name
    # may stand in for the source index ("light.glsl(12) : ...").
    _Format(
        "nvidia",
        re.compile(
            rf"^(?P<src>[^\s()]+)?\((?P<line>\d+)\)\s*:\s*(?P<sev>{_SEV})"
            rf"(?:\s+(?P<code>[A-Z]\d{{4}}))?\s*:\s*(?P<msg>.*)$",
            re.IGNORECASE,
        ),
        located=True,
    ),
    # AMD, Intel (Windows), Apple, glslang: ERROR: 0:12: msg, ERROR: 0:12:5: msg,
    # ERROR: shader.frag:12: msg (also a Windows path with its drive letter).
    _Format(
        "prefixed",
        re.compile(
            rf"^(?P<sev>{_SEV})\s*:\s*(?P<src>[A-Za-z]:[\\/][^:\s]*|[^:\s]+)"
            rf":(?P<line>\d+):(?:(?P<col>\d+):)?(?P<msg>.*)$",
            re.IGNORECASE,
        ),
        located=True,
    ),
    # No line: Mesa link errors ("error: ..."), NVIDIA ("error C5145: ..."), AMD
    # ("ERROR: error(#280) ..."), glslang ("ERROR: Linking fragment stage: ...").
    _Format(
        "unlocated",
        re.compile(
            rf"^(?P<sev>{_SEV})(?:\s+(?P<code>[A-Z]\d{{4}}))?\s*:(?P<msg>.*)$",
            re.IGNORECASE,
        ),
        located=False,
    ),
)

# "ERROR: 2 compilation errors.  No code generated." (glslang, AMD, Intel, Apple), also
# AMD's "ERROR: error(#273) 1 compilation errors.  No code generated".
_SUMMARY = re.compile(
    r"^(?:error|warning)\s*:\s*(?:error\(#\d+\)\s*)?\d+\s+compilation\s+errors?\.?"
    r"(?:\s+No\s+code\s+generated\.?)?$",
    re.IGNORECASE,
)

# Wrapper lines that are not driver messages: moderngl's banner and section titles,
# NVIDIA's per-stage headings in link logs, and underlines.
_HEADER = re.compile(
    "^(?:"
    + "|".join(
        [
            r"GLSL (?:Compiler|Linker) failed",
            *(re.escape(title) for title in STAGE_TITLES),
            r"(?:Vertex|Fragment|Geometry|Tessellation control|Tessellation evaluation"
            r"|Compute|Link) info",
            r"[=\-]{3,}",
        ]
    )
    + ")$",
    re.IGNORECASE,
)


def _severity(word: str) -> str:
    w = word.lower()
    if "warn" in w:
        return "warning"
    if w in ("note", "info"):
        return "note"
    return "error"  # error, fatal error, internal error, unimplemented


def _int_or_none(text: str | None) -> int | None:
    """A driver's line/column; 0 (written when it knows none) and absent become None."""
    if text is None:
        return None
    value = int(text)
    return value if value > 0 else None


def _source(text: str | None) -> int | str | None:
    if text is None:
        return None
    return int(text) if text.isdigit() else text


def _diagnostic(fmt: _Format, m: re.Match[str]) -> RawDiagnostic:
    groups = m.groupdict()
    raw_msg = groups["msg"]
    message = raw_msg.strip()
    code = groups.get("code")
    if code:
        message = f"{code}: {message}" if message else code
    if not message:  # "ERROR:" alone: keep what the driver wrote
        message = m.group(0).strip()
    severity = _severity(groups["sev"])
    # Mesa lists overload candidates as further "error:" lines whose text is indented
    # ("0:4(42): error:    vec4 texture(sampler2D, vec2)"): they explain the message
    # before them and are notes, not errors of their own.
    if fmt.name == "mesa" and raw_msg.startswith("  ") and message:
        severity = "note"
    if not fmt.located:
        return RawDiagnostic(severity, message)
    return RawDiagnostic(
        severity,
        message,
        line=_int_or_none(groups.get("line")),
        column=_int_or_none(groups.get("col")),
        source=_source(groups.get("src")),
    )


def _match(text: str) -> tuple[_Format, re.Match[str]] | None:
    for fmt in _FORMATS:
        m = fmt.regex.match(text)
        if m is not None:
            return fmt, m
    return None


def _append(diag: RawDiagnostic, more: str) -> RawDiagnostic:
    joined = " ".join(f"{diag.message} {more}".split())
    return RawDiagnostic(diag.severity, joined, diag.line, diag.column, diag.source)


def parse_log(log: str) -> list[RawDiagnostic]:
    """Parse a driver's compile or link info log into diagnostics, in log order.

    Each line is tried against the vendor formats (module docstring). A line that matches
    none is a continuation of the message directly above it (no blank line between) and is
    appended to it with whitespace collapsed; so is an indented line that names no line
    number. Other unmatched lines (status text such as AMD's "Fragment shader failed to
    compile with the following errors:") become ``note`` diagnostics without a line.
    moderngl's wrapper lines, NVIDIA's "Vertex info" headings and underlines are skipped,
    as are ``N compilation errors`` summaries.

    A log in which no line matches any format is returned whole as one ``error``, and a
    blank log gives ``[]``: a non-blank log never gives an empty list.
    """
    if not log.strip():
        return []
    out: list[RawDiagnostic] = []
    body: list[str] = []  # every non-header line, for the fallback
    recognised = False  # a line matched a format (summaries do not count)
    # Index in ``out`` of the message that a continuation line would extend, or None.
    open_index: int | None = None
    for raw_line in log.splitlines():
        text = raw_line.strip()
        if not text:
            open_index = None
            continue
        if _HEADER.match(text):
            open_index = None
            continue
        body.append(raw_line.rstrip())
        indented = raw_line[:1].isspace()
        found = _match(text)
        if found is not None and indented and open_index is not None and not found[0].located:
            found = None  # an indented "error: ..." inside a wrapped message
        if found is None:
            if open_index is not None:
                out[open_index] = _append(out[open_index], text)
            else:
                out.append(RawDiagnostic("note", text))
            continue
        if _SUMMARY.match(text):
            open_index = None
            continue
        recognised = True
        out.append(_diagnostic(*found))
        open_index = len(out) - 1
    if not recognised:
        whole = "\n".join(body).strip()
        if not whole:  # nothing but moderngl's banner: say so rather than quote it
            banner = log.strip().splitlines()[0].strip()
            whole = f"{banner} (the driver gave no log)"
        return [RawDiagnostic("error", whole)]
    return out


def split_moderngl_error(text: str) -> list[tuple[str | None, str]]:
    """Take a moderngl compile/link error message apart into ``(stage, log)`` pairs.

    moderngl raises ``"GLSL Compiler failed\\n\\nfragment_shader\\n===============\\n<log>"``
    for a stage that does not compile and ``"GLSL Linker failed\\n\\nProgram\\n=======\\n<log>"``
    (older versions: ``"GLSL Linker failed\\n<log>"``) when linking fails. ``stage`` is
    ``"vertex"``, ``"fragment"``, ``"geometry"``, ``"tess_control"``,
    ``"tess_evaluation"``, ``"compute"`` (also ``"task"``, ``"mesh"``) from the section
    title, ``"link"`` for any section of a ``GLSL Linker failed`` message, and None when
    the text names no stage (a bare driver log comes back as ``[(None, log)]``).

    A message holding several sections (several banners, or several titles under one)
    gives one pair per section, in order. A section's log keeps the driver's text, less
    surrounding blank lines; it may be ``""`` when the driver wrote no log. A blank
    ``text`` gives ``[]``.
    """
    if not text.strip():
        return []
    lines = text.splitlines()
    titles = {t.lower(): s for t, s in STAGE_TITLES.items()}
    sections: list[tuple[str | None, list[str]]] = []
    linking = False
    current: list[str] | None = None  # lines of the open section

    def is_underline(i: int) -> bool:
        return i < len(lines) and re.fullmatch(r"\s*[=\-]{3,}\s*", lines[i]) is not None

    i = 0
    while i < len(lines):
        stripped = lines[i].strip()
        if stripped in (_COMPILE_FAILED, _LINK_FAILED):
            linking = stripped == _LINK_FAILED
            current = None
            i += 1
            continue
        if stripped.lower() in titles and is_underline(i + 1):
            stage = "link" if linking else titles[stripped.lower()]
            current = []
            sections.append((stage, current))
            i += 2
            continue
        if current is None:
            if not stripped:
                i += 1
                continue
            current = []
            sections.append(("link" if linking else None, current))
        current.append(lines[i])
        i += 1
    if not sections:  # only banners: keep which kind of failure it was
        return [("link" if linking else None, "")]
    return [(stage, "\n".join(body).strip("\n").rstrip()) for stage, body in sections]


def strip_wrapper(text: str) -> tuple[str | None, str]:
    """``(stage, log)`` of a moderngl error message holding one section.

    A message with several sections gives their logs joined by a blank line, with their
    common stage (None if they differ); use :func:`split_moderngl_error` to keep them apart.
    """
    parts = split_moderngl_error(text)
    if not parts:
        return None, ""
    if len(parts) == 1:
        return parts[0]
    stages = {stage for stage, _ in parts}
    stage = stages.pop() if len(stages) == 1 else None
    return stage, "\n\n".join(log for _, log in parts if log)


def parse_moderngl_error(text: str) -> list[tuple[str | None, list[RawDiagnostic]]]:
    """Split a moderngl error message (:func:`split_moderngl_error`) and parse each log.

    Every section gives at least one diagnostic: a section whose log is empty (some drivers
    write none when linking fails) gets an ``error`` saying so, so a failure is never
    reported without a message.
    """
    out: list[tuple[str | None, list[RawDiagnostic]]] = []
    for stage, log in split_moderngl_error(text):
        diags = parse_log(log)
        if not diags:
            what = "linking" if stage == "link" else "compiling"
            diags = [RawDiagnostic("error", f"{what} failed and the driver gave no log")]
        out.append((stage, diags))
    return out
