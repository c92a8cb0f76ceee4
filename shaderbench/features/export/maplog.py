"""``shaderbench map-log``: a driver log an engine printed for exported shaders, mapped back
to the project's own files.

:func:`map_log` reads the log (any format :mod:`shaderbench.glsl.logparse` reads, wrapped
in moderngl's error text or not), splits it into sections by stage when it says which
stage a part is about (moderngl's titles, "Vertex shader failed to compile ...", NVIDIA's
"Fragment info", glslangValidator's file names), picks the exported file each message is
about and maps its line through the line map recorded at export. A message's source-string
number and the file's ``#line`` directives are honoured; a message naming a file is
matched to the exported files, then to the project's sources.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

from shaderbench.core.bounded import read_bounded
from shaderbench.core.confine import is_inside
from shaderbench.core.errors import (
    AmbiguousLogError,
    ExportError,
    ExportUsageError,
    NoDriverMessagesError,
)
from shaderbench.features.export.settings import EXPORT_MANIFEST
from shaderbench.features.export.write import read_export_record
from shaderbench.glsl.diagnostics import Diagnostic, RawDiagnostic, map_raw
from shaderbench.glsl.linemap import DriverLines, LineMap, SourceLocation, match_file
from shaderbench.glsl.logparse import parse_log_sections, split_moderngl_error

__all__ = ["LOG_FORMATS", "decode_log", "map_log"]

#: The log formats :func:`~shaderbench.glsl.logparse.parse_log` reads, for messages.
LOG_FORMATS = (
    "Mesa, NVIDIA, AMD, Intel, Apple, ANGLE/WebGL, glslang, Adreno, Mali, PowerVR, "
    "VideoCore, Vulkan front ends"
)
# Characters never printed as they are: C0/C1 controls (ESC starts terminal sequences) but
# tab and newline, DEL, Unicode line/paragraph separators and bidirectional controls.
# Terminal escape sequences (colour) of a logger's output: formatting, dropped.
_CSI = re.compile(r"\x1b\[[0-?]*[ -/]*[@-~]")
_CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u2028-\u202e\u2066-\u2069]")
# What counts against a log being text: NULs, undecodable bytes and controls that text
# does not hold (tab, newlines, form feed and ESC of coloured output are fine).
_NOT_TEXT = re.compile("[\x00-\x08\x0e-\x1a\x1c-\x1f\x7f\ufffd]")
_NOT_TEXT_SHARE = 0.1
_BOMS = (
    (b"\xef\xbb\xbf", "utf-8-sig"),
    (b"\xff\xfe", "utf-16"),  # PowerShell 5's "> log.txt" writes UTF-16 LE
    (b"\xfe\xff", "utf-16"),
)


def _escape_controls(text: str) -> str:
    """``text`` with ``\\r\\n`` and ``\\r`` made ``\\n``, terminal colour sequences dropped and
    every other control character written as an escape (``\\x1b``, ``\\u202e``), so it is
    safe to print on a terminal."""
    text = _CSI.sub("", text.replace("\r\n", "\n").replace("\r", "\n"))
    return _CONTROL.sub(
        lambda m: (
            f"\\x{ord(m.group()):02x}" if ord(m.group()) < 0x100 else f"\\u{ord(m.group()):04x}"
        ),
        text,
    )


def decode_log(data: bytes | str, name: str = "the log") -> str:
    """The text of a driver log read from a file or stdin, for :func:`map_log`.

    Bytes are read as UTF-8 (UTF-16 too when a byte-order mark says so) with undecodable
    bytes replaced; NULs at the end (a C buffer written whole) are dropped. Raises
    :class:`ExportUsageError` "``name`` does not look like a text log" when it holds a NUL
    or more than a tenth of it is undecodable bytes or control characters.
    """
    if isinstance(data, bytes):
        encoding = next((enc for bom, enc in _BOMS if data.startswith(bom)), "utf-8")
        text = data.decode(encoding, errors="replace")  # the codec drops its BOM
    else:
        text = data
    text = text.rstrip("\x00")
    bad = len(_NOT_TEXT.findall(text))
    if "\x00" in text or bad > _NOT_TEXT_SHARE * len(text):
        why = (
            "it holds NUL bytes"
            if "\x00" in text
            else f"{bad} of its {len(text)} characters are not text"
        )
        raise ExportUsageError(
            f"{_escape_controls(name)} does not look like a text log ({why}): give the text "
            "the driver printed (its shader or program info log)"
        )
    return text


def _no_message_found(raws: Sequence[RawDiagnostic], text: str) -> bool:
    """True when :func:`parse_log` recognised no line of ``text``: it then returns, as
    documented, the whole log as one unlocated error. A recognised message never spans
    lines and never equals its whole line (the vendor prefix is taken off)."""
    if len(raws) != 1:
        return False
    raw = raws[0]
    if raw.line is not None or raw.source is not None or raw.severity != "error":
        return False
    return "\n" in raw.message or raw.message in {line.strip() for line in text.split("\n")}


def _check_project(
    record: Mapping[str, Any], root: Path, project: str | None, target: Path
) -> None:
    """Refuse an export made from another project than ``project`` at ``root``."""
    made_from = record.get("project")
    if project is not None and isinstance(made_from, str) and made_from != project:
        raise ExportUsageError(
            f"the export in {target} was made from project {made_from!r}, not {project!r}: "
            "give the project it was exported from, or the folder of this project's export"
        )
    sources = [str(rel) for rel in dict(record.get("sources") or {})]
    if sources and not any((root / rel).is_file() for rel in sources):
        raise ExportUsageError(
            f"the export in {target} was made from {', '.join(sorted(sources))}, and none of "
            f"them is in {root}: give the project it was exported from"
        )


@dataclass
class _Export:
    """What the export record says about the exported shaders, and what the engine does
    with them (``inserted_lines``, ``source_string``: see :func:`map_log`)."""

    target: Path
    root: Path
    record: Mapping[str, Any]
    inserted_lines: int | None
    source_string: int | None
    shaders: dict[str, dict[str, Any]] = field(default_factory=dict)
    maps: dict[str, LineMap] = field(default_factory=dict)
    _lines: dict[tuple[str, int], DriverLines] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.shaders = {
            name: entry
            for name, entry in self.record["files"].items()
            if entry.get("kind") == "shader" and isinstance(entry.get("line_map"), list)
        }
        if not self.shaders:
            raise ExportError(
                f"{self.target / EXPORT_MANIFEST}: the export records no shader files"
            )
        self.maps = {
            n: _project_lines(LineMap.from_json(e["line_map"], self.root), self.root)
            for n, e in self.shaders.items()
        }

    def offset(self, name: str) -> int:
        """Lines the engine inserts after ``name``'s ``#version`` line."""
        if self.inserted_lines is not None:
            return self.inserted_lines
        return 1 if self.shaders[name].get("stage") == "combined" else 0

    def version_line(self, name: str) -> int:
        return int(self.shaders[name].get("version_line", 1))

    def driver_lines(self, name: str, source: int) -> DriverLines:
        """The engine's text of ``name`` (the exported file with the engine's lines after
        ``#version``) as source string ``source``, for its ``#line`` directives."""
        key = (name, source)
        if key not in self._lines:
            lines = self._exported_text(name).splitlines()
            at = self.version_line(name)
            engine = [*lines[:at], *([""] * self.offset(name)), *lines[at:]]
            self._lines[key] = DriverLines("\n".join(engine) + "\n", first_source=source)
        return self._lines[key]

    def _exported_text(self, name: str) -> str:
        """The exported file as it was exported; "" when it is gone or was edited since
        (then it is not what the line map describes, and its ``#line`` lines are unknown)."""
        path = self.target / name
        if not is_inside(path, [self.target]):  # a record edited by hand
            return ""
        try:
            data = read_bounded(path, 64 << 20, what="exported shader")
        except OSError:
            return ""
        digest = self.shaders[name].get("sha256")
        if digest is not None and hashlib.sha256(data).hexdigest() != digest:
            return ""
        return data.decode("utf-8", errors="replace")


def _project_lines(line_map: LineMap, root: Path) -> LineMap:
    """``line_map`` with every line that names a file outside ``root`` (a record edited by
    hand) mapped to nothing: such a file is never read, nor quoted."""
    return LineMap(loc if loc is None or is_inside(loc.file, [root]) else None for loc in line_map)


def _read_sections(log: str, log_name: str) -> list[tuple[str | None, list[RawDiagnostic]]]:
    """``(stage, diagnostics)`` of every section of ``log``: moderngl's sections, each
    split by the stages its log names. Raises :class:`NoDriverMessagesError` when no line
    of the log is a driver message."""
    parsed = []
    for section, text in split_moderngl_error(log) or [(None, log)]:
        parts = parse_log_sections(text)
        if not parts:  # a moderngl banner and title with no log under them
            what = "linking" if section == "link" else "compiling"
            parts = [(None, [RawDiagnostic("error", f"{what} failed and the driver gave no log")])]
        parsed.append((section, text, parts))
    if all(
        _no_message_found([d for _, raws in parts for d in raws], text) for _, text, parts in parsed
    ):
        raise NoDriverMessagesError(
            f"no driver messages found in {_escape_controls(log_name)} (formats: {LOG_FORMATS})",
            log,
        )
    return [(part or section, raws) for section, _, parts in parsed for part, raws in parts]


def _changed_sources(export: _Export) -> list[Diagnostic]:
    """A warning for every project source that changed since the export."""
    out: list[Diagnostic] = []
    for rel, digest in sorted(dict(export.record.get("sources") or {}).items()):
        path = export.root / rel
        if not is_inside(path, [export.root]):  # a record edited by hand: never read outside
            continue
        try:
            current = hashlib.sha256(path.read_text(encoding="utf-8").encode("utf-8")).hexdigest()
        except (OSError, UnicodeDecodeError):
            current = None
        if current != digest:
            what = "no longer exists" if current is None else "changed"
            out.append(
                Diagnostic(
                    "warning",
                    f"{what} since it was exported to {export.target}; mapped lines may be off "
                    "(export again)",
                    path,
                )
            )
    return out


def _exported_name(source: str) -> str:
    """The file name a log's source names (``C:\\x\\phong.frag`` -> ``phong.frag``)."""
    return PurePosixPath(source.replace("\\", "/")).name


def _stage_file(export: _Export, stage: str | None) -> Path | None:
    """The exported shader of ``stage`` (``vertex``/``fragment``), or None (a link
    message, or no such file)."""
    for name, entry in export.shaders.items():
        if stage in ("vertex", "fragment") and entry.get("stage") in (stage, "combined"):
            return export.target / name
    return None


def _pick_file(raw: RawDiagnostic, section: str | None, stage: str | None, export: _Export) -> str:
    """The exported file a located message is about: the file the log names, else the
    stage of its section, else ``stage``, else the only shader file."""
    shaders = export.shaders
    by_stage: dict[str, str] = {}
    for name, entry in shaders.items():
        if entry.get("stage") == "combined":
            by_stage.setdefault("vertex", name)
            by_stage.setdefault("fragment", name)
        else:
            by_stage[str(entry.get("stage"))] = name
    if isinstance(raw.source, str):
        base = PurePosixPath(raw.source.replace("\\", "/")).name
        if base in shaders:
            return base
    for s in (section, stage):
        if s is not None and s in by_stage:
            return by_stage[s]
    if len(shaders) == 1:
        return next(iter(shaders))
    named = " names no file"
    if isinstance(raw.source, str):
        named = f" names {raw.source!r}, which is no exported file,"
    raise AmbiguousLogError(
        f"the log{named} and {export.target} holds {len(shaders)} exported shaders "
        f"({', '.join(sorted(shaders))}): give --stage vertex or --stage fragment"
    )


def _project_file(raw: RawDiagnostic, export: _Export) -> Path | None:
    """The project source a message names when it names no exported file (a log of the
    project's own file, or a ``#line`` name the export kept)."""
    if not isinstance(raw.source, str):
        return None
    base = PurePosixPath(raw.source.replace("\\", "/")).name
    if base in export.shaders:
        return None
    sources = [
        export.root / rel
        for rel in dict(export.record.get("sources") or {})
        if is_inside(export.root / rel, [export.root])
    ]
    return match_file(raw.source, sources)


def _map_one(
    raw: RawDiagnostic, section: str | None, stage: str | None, export: _Export
) -> list[Diagnostic]:
    """One located message, at the project file and line it is about."""
    label = section if section in ("vertex", "fragment", "link") else stage
    named = _project_file(raw, export)
    if named is not None:
        assert raw.line is not None
        return map_raw([raw], LineMap([None] * (raw.line - 1) + [SourceLocation(named, raw.line)]))
    if isinstance(raw.source, str) and _exported_name(raw.source) not in export.shaders:
        # the log names another file (an engine's own shader): never pinned on this export
        where = _escape_controls(raw.source)
        return [
            Diagnostic(
                raw.severity,
                f"{raw.text} (in {where}:{raw.line}, which is no file of this export or "
                "project: not mapped)",
                stage=label,
                code=raw.code,
            )
        ]
    name = _pick_file(raw, section, stage, export)
    entry = export.shaders[name]
    if entry.get("stage") != "combined":
        label = entry.get("stage")
    line, why = _file_line(raw, name, export)
    if line is None:
        return [Diagnostic(raw.severity, f"{raw.text} ({why})", stage=label, code=raw.code)]
    if export.maps[name].lookup(line) is None:
        return [
            Diagnostic(
                raw.severity,
                f"{raw.text} (at {name}:{line}, a line that comes from no project source)",
                stage=label,
                code=raw.code,
            )
        ]
    moved = RawDiagnostic(raw.severity, raw.message, line, raw.column, None, raw.code)
    return map_raw([moved], export.maps[name], stage=label)


def _file_line(raw: RawDiagnostic, name: str, export: _Export) -> tuple[int | None, str]:
    """``(line of the exported file, "")`` a message's (source, line) stands for, or
    ``(None, why)``: a line the engine inserted, or another source string's."""
    assert raw.line is not None
    wanted = export.source_string
    if wanted is not None and isinstance(raw.source, int) and raw.source != wanted:
        return None, f"at line {raw.line} of source string {raw.source}, not {name}'s ({wanted})"
    first = wanted if wanted is not None else raw.source if isinstance(raw.source, int) else 0
    lines = export.driver_lines(name, first)
    key = raw.source if isinstance(raw.source, int) else first
    engine_line = lines.lookup(raw.source, raw.line) if isinstance(raw.source, str) else None
    engine_line = engine_line or lines.lookup(key, raw.line) or raw.line
    version_line, offset = export.version_line(name), export.offset(name)
    if version_line < engine_line <= version_line + offset:
        return None, (f"at line {engine_line} of {name}: a line the engine inserted after #version")
    return (engine_line - offset if engine_line > version_line + offset else engine_line), ""


def map_log(
    log: str,
    *,
    project_root: Path,
    target: Path,
    stage: str | None = None,
    inserted_lines: int | None = None,
    source_string: int | None = None,
    project: str | None = None,
    log_name: str = "the log",
) -> list[Diagnostic]:
    """Map a driver ``log`` for shaders exported to ``target`` back to the project's files.

    ``log`` is any format :func:`~shaderbench.glsl.logparse.parse_log` reads, optionally
    wrapped in moderngl's error text. A log holding several shaders' sections is split by
    stage where it says which stage a part is about (moderngl's titles, "Vertex shader
    failed to compile ...", NVIDIA's "Fragment info"): each part's messages go to that
    stage's exported file. ``stage`` (``"vertex"``/``"fragment"``) says which exported
    file a message about "source 0" is about when nothing else does. ``inserted_lines`` is
    the number of lines the engine inserts right after ``#version`` (default 1 for the
    combined layout, its ``#define VERTEX_SHADER`` line, else 0). ``source_string`` is the
    source-string number the engine gives the exported file when it compiles it from
    several strings (messages about other strings are reported without a file); by default
    any number is taken for the exported file. ``#line`` directives of an unchanged
    exported file are honoured. A message naming a file is mapped to the exported file of
    that name, else to the project source of that name. A warning comes first for every
    project source that changed since the export. Control characters of the log are
    escaped (``\\x1b``), so every message is safe to print. A blank log gives one note,
    "``log_name`` is empty".

    Raises :class:`ExportUsageError` when ``target`` holds no export, when the export was
    made from another project (its name differs from ``project``, or none of its sources
    is in ``project_root``), and (:class:`AmbiguousLogError`) when a message cannot be
    assigned to a file; :class:`NoDriverMessagesError` when no line of the log is a driver
    message.
    """
    target = Path(target)
    root = Path(project_root)
    record = read_export_record(target)
    _check_project(record, root, project, target)
    export = _Export(target, root, record, inserted_lines, source_string)
    log = _escape_controls(log)
    if not log.strip():
        return [Diagnostic("note", f"{_escape_controls(log_name)} is empty")]
    sections = _read_sections(log, log_name)
    out = _changed_sources(export)
    # a big log repeats its messages (each compile, each frame): each is mapped once
    mapped: dict[tuple[RawDiagnostic, str | None, str | None], list[Diagnostic]] = {}
    for section, raws in sections:
        for raw in raws:
            if raw.line is not None:
                key = (raw, raw.code, section)  # code takes no part in comparing raws
                held = mapped.get(key)
                if held is None:
                    held = mapped[key] = _map_one(raw, section, stage, export)
                out.extend(held)
            else:
                label = section if section is not None else stage
                # a message of a source string (0:-5(3): a line the driver could not give)
                # is about the exported file of its stage, at no line; a link message is not
                about_file = raw.source is not None or section in ("vertex", "fragment")
                where = _stage_file(export, label) if about_file else None
                out.append(Diagnostic(raw.severity, raw.text, where, stage=label, code=raw.code))
    return out
