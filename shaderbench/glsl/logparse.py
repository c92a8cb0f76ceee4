"""Parse GLSL compiler and linker info logs into :class:`RawDiagnostic` values.

Every line is searched for a message in any vendor's form (the table is in
:mod:`shaderbench.glsl.logformats`)::

    Mesa             0:12(5): error: `foo' undeclared     0:2(1): preprocessor error: ...
    NVIDIA           0(12) : error C1008: undefined variable "foo"    (0) : error C5145: ...
    3Dlabs family    ERROR: 0:12: 'foo' : undeclared identifier   (AMD, Intel, Apple, ANGLE,
                     ERROR: 0:89: error(#143) ...  ERROR: f.frag:12:5:  Adreno, PowerVR,
                                                                    glslang)
    Mali             0:11: L0001: Expected token ...
    VideoCore IV     ERROR:SEMANTIC-4 (vertex shader, line 12) ...   ERROR:LINK-7 (line -1)
    clang style      shader.frag:12: error: ...  f.hlsl:9:10: error: ...  (glslc, DXC, Metal)
    no line          error: fragment shader lacks `main'    ERROR: One or more attached ...

wherever the line puts it: what comes before (an application's tag, a timestamp, Android's
logcat columns, Wine's debug channel) is a prefix and stays out of the message, and several
messages on one line are split. The vendor's code goes into ``RawDiagnostic.code``.

Line and column numbers stay as the driver wrote them (mapping them back to the user's
files is :func:`shaderbench.glsl.diagnostics.map_raw`'s job); a line or column of ``0`` or
``-1``, which drivers write when they know none, becomes ``None``.

Header and summary lines are never errors: headers ("Vertex shader failed to compile with
the following errors:", "Compile failed.", "SHADER_COMPILATION_ERROR for:FRAGMENT") are
kept as notes; summaries ("3 compilation errors.  No code generated.", "1 error
generated."), NVIDIA's "Vertex info" headings, underlines, numbered source lines an
application printed and clang's quoted source lines and carets are dropped. A header that
names a stage starts a section of that stage (:func:`parse_log_sections`).

moderngl wraps logs in its own text (``GLSL Compiler failed``, a ``fragment_shader`` title
and an underline). :func:`split_moderngl_error` takes such a message apart into
``(stage, log)`` pairs; :func:`parse_moderngl_error` also parses each log.
:func:`parse_log` skips those wrapper lines itself, so it can be given either.

Parsing is linear in the size of the log (each distinct line is scanned once, and every
pattern fails at once in the middle of a word).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from shaderbench.glsl.diagnostics import RawDiagnostic
from shaderbench.glsl.logformats import (
    Anchor,
    code_of,
    find_located,
    find_unlocated,
    header_stage,
    is_caret,
    is_failure_message,
    is_header,
    is_source_listing,
    is_summary,
    severity_of,
    split_glued,
)

__all__ = [
    "STAGE_TITLES",
    "parse_log",
    "parse_log_sections",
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

# Wrapper lines that are not driver messages: moderngl's banner and section titles,
# NVIDIA's per-stage headings ("Vertex info"), and underlines. Dropped.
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
_CSI = re.compile(r"\x1b\[[0-?]*[ -/]*[@-~]")
_HEADER_MAX = max(40, *(len(t) for t in STAGE_TITLES))
# NVIDIA lists overload candidates under a message, indented: "    (0) : float f(float)".
_CANDIDATE = re.compile(r"^\s+\(\d+\)\s*:\s*(?P<text>\S.*)$")
_DIGITS = re.compile(r"\d")
_SEPARATORS = ":]>) \t|"


def _int_or_none(value: int | None) -> int | None:
    """A driver's line/column; 0 and -1 (written when it knows none) become None."""
    return value if value is not None and value > 0 else None


def _source(text: str | None) -> int | str | None:
    if not text:
        return None
    return int(text) if text.isdigit() else text


def _shared_prefix(line: str, prefix: str) -> tuple[int, bool]:
    """``(length, whole)``: how much of ``line`` repeats ``prefix`` (digits may differ, as
    in timestamps), cut back to a separator; ``whole`` when all of ``prefix`` repeats."""
    if not prefix or not line:
        return 0, False
    a = _DIGITS.sub("0", line[: len(prefix)])
    b = _DIGITS.sub("0", prefix)
    n = 0
    while n < len(a) and a[n] == b[n]:
        n += 1
    if n == len(prefix):
        return n, True
    if n == len(prefix.rstrip()) and line[n : n + 1].isspace():
        return n, True  # the same prefix, padded differently
    while n > 0 and line[n - 1] not in _SEPARATORS:
        n -= 1
    return (n, False) if n >= 4 else (0, False)


@dataclass(slots=True)
class _Scan:
    """What a first look at one line found: its located messages, else its unlocated one."""

    located: list[Anchor]
    unlocated: Anchor | None
    #: the located messages, each with the messages glued after it (made on first use)
    messages: list[tuple[RawDiagnostic, list[str]]] | None = None

    @property
    def prefix_end(self) -> int | None:
        if self.located:
            return self.located[0].start
        if self.unlocated is not None:
            return self.unlocated.start
        return None


def _message(
    raw_msg: str, code: str | None, *, split: bool = True
) -> tuple[str, str | None, list[str]]:
    """``(message, code, glued)`` of the text after a location: the location's ``code`` is
    put first (``"C1008: ..."``), else the code the text holds is found; ``glued`` are the
    messages glued after it on the same line (``split``)."""
    parts = split_glued(raw_msg.strip()) if split else [raw_msg.strip()]
    message = parts[0]
    found = code or code_of(message)
    if code:
        message = f"{code}: {message}" if message else code
    return message, found, parts[1:]


def _located_messages(text: str, anchors: list[Anchor]) -> list[tuple[RawDiagnostic, list[str]]]:
    """The messages of a line at its ``anchors``, each with the messages glued after it."""
    out = []
    for j, a in enumerate(anchors):
        end = anchors[j + 1].start if j + 1 < len(anchors) else len(text)
        raw_msg = text[a.end : end]
        message, code, glued = _message(raw_msg, a.code)
        if not message:
            message = text[a.start : a.end].strip()
        severity = severity_of(a.severity)
        # Mesa lists overload candidates as further "error:" lines whose text is
        # indented ("0:4(42): error:    vec4 texture(sampler2D, vec2)"): they explain
        # the message before them and are notes, not errors of their own.
        if a.kind == "mesa" and raw_msg.startswith("  ") and raw_msg.strip():
            severity = "note"
        line = _int_or_none(a.line)
        column = _int_or_none(a.column) if line is not None else None
        source = _source(a.source)
        out.append((RawDiagnostic(severity, message, line, column, source, code), glued))
    return out


_NOTHING = _Scan([], None)
_SCAN_CACHE = 100_000  # distinct lines remembered


def _scan(text: str) -> _Scan:
    low = text.lower()
    located = find_located(text, low)
    if located:
        return _Scan(located, None)
    unlocated = find_unlocated(text, low)
    return _NOTHING if unlocated is None else _Scan([], unlocated)


class _Parser:
    """One pass over a log's lines (see :func:`parse_log_sections`)."""

    def __init__(self, lines: list[str]) -> None:
        self.lines = lines
        # Big logs repeat their lines (the same warning every frame): each is scanned once.
        seen: dict[str, _Scan] = {}
        self.scans = []
        for t in lines:
            scan = seen.get(t)
            if scan is None:
                scan = _scan(t)
                if len(seen) < _SCAN_CACHE:
                    seen[t] = scan
            self.scans.append(scan)
        self.sections: list[tuple[str | None, list[RawDiagnostic]]] = [(None, [])]
        self.recognised = False  # a message was found (summaries and headers do not count)
        self.open: RawDiagnostic | None = None  # the message a continuation would extend
        self.open_index = 0  # where it is in self.out
        self.more: list[str] = []  # its continuation lines, not written into it yet
        self.open_prefix = ""
        self.after_caret = False

    @property
    def out(self) -> list[RawDiagnostic]:
        return self.sections[-1][1]

    # ------------------------------------------------------------------ output

    def emit(self, diag: RawDiagnostic) -> None:
        self.flush()
        self.out.append(diag)
        self.open = diag
        self.open_index = len(self.out) - 1
        self.recognised = True

    def close(self) -> None:
        self.flush()
        self.open = None

    def flush(self) -> None:
        """Write the continuations gathered for the open message into it."""
        if not self.more:
            return
        d = self.out[self.open_index]
        joined = " ".join([" ".join(d.message.split()), *self.more])
        self.out[self.open_index] = RawDiagnostic(
            d.severity, joined, d.line, d.column, d.source, d.code
        )
        self.more = []

    def start_section(self, stage: str | None) -> None:
        if stage is None:
            return
        self.flush()
        current, diags = self.sections[-1]
        if not diags:
            self.sections[-1] = (stage, diags)
        elif stage != current:
            self.sections.append((stage, []))

    def extend_open(self, more: str) -> None:
        """Append ``more`` to the open message (whitespace collapsed; written at flush)."""
        words = " ".join(more.split())
        if words:
            self.more.append(words)

    # ------------------------------------------------------------------ lines

    def run(self) -> None:
        for i, text in enumerate(self.lines):
            self.line(i, text)

    def line(self, i: int, text: str) -> None:
        stripped = text.strip()
        if not stripped:
            self.close()
            self.after_caret = False
            return
        if len(stripped) <= _HEADER_MAX and _HEADER.match(stripped):
            self.start_section(header_stage(stripped))
            self.close()
            return
        scan = self.scans[i]
        if scan.located:
            self.located(text, scan)
            return
        rest, continues = self.strip_prefix(i, text)
        if not rest:  # a logger's prefix with nothing after it: a blank line
            self.close()
            self.after_caret = False
            return
        if len(rest) <= _HEADER_MAX and _HEADER.match(rest):
            self.start_section(header_stage(rest))
            self.close()
            return
        indented = text[:1].isspace()
        u = scan.unlocated
        lead = len(text) - len(text.lstrip())
        if u is not None and not (indented and self.open is not None and u.start == lead):
            self.unlocated(text, u)
            return
        self.other(i, text, rest, continues)

    def strip_prefix(self, i: int, text: str) -> tuple[str, bool]:
        """``(rest, continues)``: ``text`` less the prefix it shares with the nearest message
        line (a logger's timestamp and tag); ``continues`` is False when it shares only part
        of the open message's prefix (another logger line, not a continuation)."""
        best = 0
        continues = True
        if self.open is not None and self.open_prefix:
            best, whole = _shared_prefix(text, self.open_prefix)
            # another line of the same logger continues the message only when indented
            continues = whole or best == 0 or text[best : best + 1].isspace()
        if best == 0:
            best = self.neighbour_prefix(text, range(i + 1, min(i + 50, len(self.lines))))
        if best == 0 and self.open is None:
            best = self.neighbour_prefix(text, range(i - 1, max(i - 50, -1), -1))
        return text[best:].strip(), continues

    def neighbour_prefix(self, text: str, lines: range) -> int:
        """How much of ``text`` repeats the prefix of the first message line in ``lines``."""
        for j in lines:
            end = self.scans[j].prefix_end
            if end is not None:
                return _shared_prefix(text, self.lines[j][:end])[0]
        return 0

    def other(self, i: int, text: str, rest: str, continues: bool) -> None:
        """A line that is no message: a summary, a header, source, or a continuation."""
        if is_summary(rest):
            self.close()
            return
        if is_caret(rest):
            self.after_caret = True
            return
        indented = text[:1].isspace()
        if self.after_caret and indented:
            return  # clang's fix-it under a caret
        self.after_caret = False
        if is_source_listing(rest):
            self.close()
            return
        m = _CANDIDATE.match(text)
        if m is not None and self.open is not None:
            self.out.append(RawDiagnostic("note", m.group("text").strip()))
            return
        if self.open is not None and continues and not is_header(rest):
            following = self.lines[i + 1] if i + 1 < len(self.lines) else ""
            if indented and is_caret(following):
                return  # the source line clang quotes above its caret
            self.extend_open(rest)
            return
        self.start_section(header_stage(rest) if is_header(rest) else None)
        self.out.append(RawDiagnostic("note", rest))
        self.close()

    # ------------------------------------------------------------------ messages

    def located(self, text: str, scan: _Scan) -> None:
        self.open_prefix = text[: scan.located[0].start]
        self.after_caret = False
        if scan.messages is None:  # lines of the same text share their scan: read once
            scan.messages = _located_messages(text, scan.located)
        for diag, glued in scan.messages:
            self.emit(diag)
            self.glued(glued)

    def unlocated(self, line: str, a: Anchor) -> None:
        """The message of ``line`` that starts at ``a``, which names no line."""
        self.open_prefix = line[: a.start]
        self.after_caret = False
        if is_summary(line[a.start :]):
            self.close()
            return
        message, code, glued = _message(line[a.end :], a.code)
        self.unlocated_message(a, message or line.strip(), code)
        self.glued(glued)

    def unlocated_message(self, a: Anchor, message: str, code: str | None) -> None:
        if is_failure_message(message) and not a.code:
            # "ERROR: Error compiling fragment shader": an application saying so
            self.start_section(header_stage(message))
            self.out.append(RawDiagnostic("note", message))
            self.close()
        else:
            self.emit(RawDiagnostic(severity_of(a.severity), message, code=code))

    def glued(self, parts: list[str]) -> None:
        """Messages glued after another on its line, each starting with its ERROR:."""
        for text in parts:
            if is_summary(text):
                self.close()
                continue
            u = find_unlocated(text)
            if u is None or u.start != 0:  # cannot happen: a part starts with "ERROR:"
                continue
            message, code, _ = _message(text[u.end :], u.code, split=False)
            self.unlocated_message(u, message or text.strip(), code)

    def result(self, log: str) -> list[tuple[str | None, list[RawDiagnostic]]]:
        self.flush()
        if not self.recognised:
            body = [t.rstrip() for t in self.lines if t.strip() and not _HEADER.match(t.strip())]
            whole = "\n".join(body).strip()
            if not whole:  # nothing but moderngl's banner: say so rather than quote it
                banner = log.strip().splitlines()[0].strip()
                whole = f"{banner} (the driver gave no log)"
            return [(None, [RawDiagnostic("error", whole)])]
        return [(stage, diags) for stage, diags in self.sections if diags]


def parse_log_sections(log: str) -> list[tuple[str | None, list[RawDiagnostic]]]:
    """Parse a log into ``(stage, diagnostics)`` sections, in log order.

    A header line that names a stage ("Vertex shader failed to compile with the
    following errors:", NVIDIA's "Fragment info", "SHADER_COMPILATION_ERROR for:FRAGMENT",
    "Failed to link program") starts a section of that stage (``"vertex"``,
    ``"fragment"``, ..., ``"link"``); what comes before the first such header has stage
    None. Sections without diagnostics are left out. See :func:`parse_log` for the rest.
    """
    if not log.strip():
        return []
    if "\x1b" in log:  # a coloured logger's escape sequences: formatting, not text
        log = _CSI.sub("", log)
    parser = _Parser(log.splitlines())
    parser.run()
    return parser.result(log)


def parse_log(log: str) -> list[RawDiagnostic]:
    """Parse a driver's compile or link info log into diagnostics, in log order.

    Every line is searched for a message in any vendor's form
    (:mod:`shaderbench.glsl.logformats`), wherever it starts: what comes before it (an
    application's tag, a timestamp, Android's logcat columns, Wine's debug channel) is a
    prefix and stays out of the message. Several messages on one line are split.

    A line that holds no message is, in this order:

    - dropped when it is moderngl's wrapper, NVIDIA's "Vertex info" heading or an
      underline, a summary ("3 compilation errors.  No code generated.", "1 error
      generated."), a numbered source line an application printed, or clang's quoted
      source line and caret;
    - a ``note`` when it is a header ("Vertex shader failed to compile with the following
      errors:", "Shader compile log:", "COMPILE_ERROR") or an unlocated message that only
      says compiling failed ("ERROR: Error compiling fragment shader"): headers and
      summaries are never errors;
    - otherwise the continuation of the message directly above it (no blank line
      between, and the same logger prefix), appended with whitespace collapsed; NVIDIA's
      indented overload candidates ("    (0) : float f(float)") become notes;
    - otherwise a ``note``.

    A log in which no line holds a message is returned whole as one ``error``, and a
    blank log gives ``[]``: a non-blank log never gives an empty list.
    """
    return [d for _, diags in parse_log_sections(log) for d in diags]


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
