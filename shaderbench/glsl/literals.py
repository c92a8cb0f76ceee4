"""Tweak mode: numeric literals that can stand as uniforms, and edits that change only them.

As in Processing's Tweak Mode, an edit that changes nothing but the values of numbers can be
shown without compiling: the running program is compiled once with every *tweakable*
literal replaced by a uniform (``_sb_lit_0``, ``_sb_lit_1``, ...), and an edit that changes
only those literals is shown by writing the new values into the uniforms. The real text is
compiled later (when idle) and gives the same image within float rounding.

Pure text (no GL). A literal is tweakable when a uniform of its type may stand where it
stands; it is not (and an edit of it takes the normal compile) when it is:

- outside a function body: global initialisers (constant expressions in GLSL),
  ``layout(...)`` qualifiers, array sizes of globals, struct members and parameters;
- inside ``[...]``: array sizes and indices (an index of a sampler array must be constant);
- in a ``const`` declaration (its initialiser may feed a constant expression);
- in a ``case`` label (it must be a constant expression);
- in the arguments of a built-in that needs a constant (``textureOffset``, ``texelFetchOffset``
  and the other ``*Offset`` functions, ``textureGather``'s component, ``EmitStreamVertex``);
- in the arguments of a function-like macro (its body may paste or stringify them);
- a ``double`` literal (``1.0lf``: a double uniform needs fp64) or one out of its type's
  range (an int above ``2**31 - 1``, a float that overflows float32);
- before the first place the uniforms can be declared (inside a preprocessor conditional that
  opens before any code at top level).

Preprocessor lines (``#version``, ``#define N 3``, ...) are single tokens to the scanner: a
number edited inside one changes that token, so the edit is not literal-only.

Loop bounds are tweakable: shaderbench's GLSL is 3.30 or later (``preprocess.MIN_VERSION``),
where a loop's condition may be any boolean expression, uniforms included (GLSL ES 1.00's
constant-bound loops do not apply).

An edit is literal-only when both texts have the same tokens (comments and white space
aside) except numbers, every changed number keeps its kind (int stays int, uint stays uint,
float stays float: ``1`` -> ``1.0`` is a change of type), and every changed number is
tweakable. The uniforms are declared on the line of the first top-level code token, so the
rewritten text keeps the line numbers of the original.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from shaderbench.glsl._scan import IDENT, NUMBER, PP, ScanError, Token, tokenize
from shaderbench.glsl.contract import RESERVED_PREFIX

__all__ = [
    "LITERAL_PREFIX",
    "Literal",
    "LiteralChange",
    "LiteralDiff",
    "TweakSource",
    "diff_literals",
    "find_literals",
    "number_at",
    "scrub_literal",
    "tweak_source",
    "tweak_values",
]

#: Uniforms standing for literals are named ``_sb_lit_<tag><n>``.
LITERAL_PREFIX = f"{RESERVED_PREFIX}lit_"

FLOAT = "float"
INT = "int"
UINT = "uint"
DOUBLE = "double"

#: Built-ins whose arguments (some of them) must be constant expressions.
_CONSTANT_ARGS = frozenset(
    {
        "textureOffset",
        "textureProjOffset",
        "textureLodOffset",
        "textureProjLodOffset",
        "textureGradOffset",
        "textureProjGradOffset",
        "texelFetchOffset",
        "textureGather",
        "textureGatherOffset",
        "textureGatherOffsets",
        "EmitStreamVertex",
        "EndStreamPrimitive",
    }
)
_CONDITIONAL_OPEN = frozenset({"if", "ifdef", "ifndef"})


@dataclass(frozen=True)
class Literal:
    """A numeric literal of a source.

    ``index`` is its position in the scanner's token list, ``start``/``end`` its offsets in
    the text, ``line`` counts from 1. ``kind`` is ``"float"``, ``"int"``, ``"uint"`` or
    ``"double"``; ``value`` the number it denotes (``None`` when it is not a valid GLSL
    literal, e.g. ``09``). ``blocked`` says why it cannot be a uniform (empty: it can).
    """

    index: int
    text: str
    kind: str
    value: float | int | None
    start: int
    end: int
    line: int
    blocked: str = ""

    @property
    def tweakable(self) -> bool:
        return not self.blocked


@dataclass(frozen=True)
class LiteralChange:
    """One literal whose value changed: ``uniform`` stands for it in the tweak program."""

    uniform: str
    old: Literal
    new: Literal


@dataclass(frozen=True)
class LiteralDiff:
    """How a new text differs from the running one.

    ``literal_only``: the same program but for tweakable literals' values (no change at all,
    or comments and white space only, count too: then ``changes`` is empty).
    ``reason``: why it is not literal-only (empty when it is), naming the first line that
    differs in the new text. ``values``: every tweak uniform's value for the new text (set
    them all; meaningful only when literal-only).
    """

    literal_only: bool
    changes: tuple[LiteralChange, ...] = ()
    reason: str = ""
    values: dict[str, float | int] = field(default_factory=dict)


@dataclass(frozen=True)
class TweakSource:
    """A source with its tweakable literals replaced by uniforms.

    ``code`` keeps the original's line count and lines; ``uniforms`` maps each uniform's
    name to ``(glsl type, value)`` in the order of the literals; ``literals`` are those
    literals (literal ``k`` is uniform ``names[k]``).
    """

    code: str
    uniforms: dict[str, tuple[str, float | int]]
    literals: tuple[Literal, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.uniforms)


# -- single literals ------------------------------------------------------------------------


def _kind(text: str) -> str:
    low = text.lower()
    if low.endswith("lf"):
        return DOUBLE
    if low.startswith("0x"):
        return UINT if low.endswith("u") else INT
    if low.endswith("u"):
        return UINT
    if low.endswith("f") or "." in low or "e" in low:
        return FLOAT
    return INT


def _value(text: str, kind: str) -> float | int | None:
    """The number a literal denotes, or None when GLSL would not accept it."""
    low = text.lower()
    if kind in (FLOAT, DOUBLE):
        try:
            return float(low.rstrip("lf"))
        except ValueError:  # pragma: no cover - the scanner only yields numbers
            return None
    digits = low.rstrip("u")
    try:
        if digits.startswith("0x"):
            return int(digits, 16)
        if len(digits) > 1 and digits.startswith("0"):
            return int(digits, 8)
        return int(digits, 10)
    except ValueError:  # 09: not an octal number
        return None


def _range_problem(kind: str, value: float | int | None) -> str:
    if value is None:
        return "not a valid GLSL number"
    if kind == DOUBLE:
        return "a double (a double uniform needs fp64)"
    if kind == FLOAT:
        with np.errstate(over="ignore"):
            if not math.isfinite(float(np.float32(value))):
                return "too big for a float"
        return ""
    if kind == INT and value > 2**31 - 1:
        return "too big for an int uniform"
    if kind == UINT and value > 2**32 - 1:
        return "too big for a uint"
    return ""


# -- context of each literal ---------------------------------------------------------------


@dataclass
class _Scan:
    """State of the walk over the tokens (see :func:`_contexts`)."""

    braces: list[str] = field(default_factory=list)  # "function" | "other" per open {
    parens: list[str] = field(default_factory=list)  # why each open ( blocks, or ""
    brackets: int = 0
    statement_const: bool = False  # inside a const declaration (to its ;)
    case_label: int = 0  # > 0 inside `case ...:` (counts the ?s to match their :s)
    conditional: int = 0  # open #if / #ifdef / #ifndef
    boundary: bool = True  # the last code token ended a top-level declaration or definition
    start: int | None = None  # token index where the uniforms are declared


def _macro_functions(tokens: list[Token]) -> set[str]:
    """Names of the function-like macros ``#define NAME(`` (no space before the paren)."""
    names = set()
    for t in tokens:
        if t.kind == PP and t.directive == "define":
            rest = t.text.split("define", 1)[1].lstrip(" \t")
            name = rest.split("(", 1)[0]
            if "(" in rest and name.isidentifier() and rest[len(name)] == "(":
                names.add(name)
    return names


def _block_reason(s: _Scan) -> str:
    for why in s.parens:
        if why:
            return why
    if s.brackets:
        return "inside [...] (an array size or index)"
    if not s.braces or s.braces[0] != "function":
        return "outside a function body (global initialisers and qualifiers must be constant)"
    if s.statement_const:
        return "in a const declaration (it may feed a constant expression)"
    if s.case_label:
        return "in a case label (it must be constant)"
    return ""


def _open_paren(s: _Scan, tokens: list[Token], i: int, macros: set[str]) -> None:
    prev = _previous_code(tokens, i)
    why = ""
    if prev is not None and prev.kind == IDENT:
        if prev.text == "layout":
            why = "in a layout qualifier"
        elif prev.text in _CONSTANT_ARGS:
            why = f"an argument of {prev.text} (it needs a constant)"
        elif prev.text in macros:
            why = f"an argument of the macro {prev.text}"
    s.parens.append(why)


def _previous_code(tokens: list[Token], i: int) -> Token | None:
    for j in range(i - 1, -1, -1):
        if tokens[j].kind != PP:
            return tokens[j]
    return None


def _step(s: _Scan, tokens: list[Token], i: int, macros: set[str]) -> None:
    """Update the walk's state for ``tokens[i]`` (not a number)."""
    t = tokens[i]
    if t.kind == PP:
        if t.directive in _CONDITIONAL_OPEN:
            s.conditional += 1
        elif t.directive == "endif":
            s.conditional = max(0, s.conditional - 1)
        return
    if s.start is None and s.boundary and s.conditional == 0:
        s.start = i
    text = t.text
    s.boundary = False
    if t.kind == IDENT:
        if text == "const" and s.braces and s.braces[0] == "function":
            s.statement_const = True
        elif text == "case" and s.braces:
            s.case_label = 1
        return
    if text == "{":
        prev = _previous_code(tokens, i)
        top_level_body = not s.braces and prev is not None and prev.text == ")"
        s.braces.append("function" if top_level_body or s.braces[:1] == ["function"] else "other")
    elif text == "}":
        closed = s.braces.pop() if s.braces else ""
        s.statement_const = False
        s.boundary = closed == "function" and not s.braces
    elif text == "(":
        _open_paren(s, tokens, i, macros)
    elif text == ")":
        if s.parens:
            s.parens.pop()
    elif text == "[":
        s.brackets += 1
    elif text == "]":
        s.brackets = max(0, s.brackets - 1)
    elif text == ";" and not s.parens:
        s.statement_const = False
        s.boundary = not s.braces
    elif text == "?" and s.case_label:
        s.case_label += 1
    elif text == ":" and s.case_label:
        s.case_label -= 1


def _analyse(code: str, tokens: list[Token]) -> tuple[list[Literal], int]:
    """The literals and the offset where uniforms can be declared (``len(code)``: none)."""
    macros = _macro_functions(tokens)
    s = _Scan()
    found: list[Literal] = []
    for i, t in enumerate(tokens):
        if t.kind != NUMBER:
            _step(s, tokens, i, macros)
            continue
        kind = _kind(t.text)
        value = _value(t.text, kind)
        blocked = _range_problem(kind, value) or _block_reason(s)
        if not blocked and s.start is None:
            blocked = "before any top-level code outside #if (no place to declare a uniform)"
        found.append(Literal(i, t.text, kind, value, t.start, t.end, t.line, blocked))
    if s.braces or s.parens or s.brackets:
        why = "in text whose brackets do not balance (preprocessor branches?)"
        found = [lit if lit.blocked else _blocked(lit, why) for lit in found]
    at = len(code) if s.start is None else tokens[s.start].start
    return found, at


@functools.lru_cache(maxsize=16)
def _scanned(code: str) -> tuple[tuple[Token, ...], tuple[Literal, ...], int]:
    """``code``'s tokens, literals and uniforms' place, kept for the last few texts: tweak
    mode compares each save with the same base text (its twin's), stage by stage."""
    tokens = tokenize(code)
    found, at = _analyse(code, tokens)
    return tuple(tokens), tuple(found), at


def find_literals(code: str) -> list[Literal]:
    """Every numeric literal of ``code``, in order, each with why it cannot be a uniform.

    Raises ``glsl._scan.ScanError`` (a ``ValueError``) on an unterminated comment.
    """
    return list(_scanned(code)[1])


def _blocked(lit: Literal, why: str) -> Literal:
    return Literal(lit.index, lit.text, lit.kind, lit.value, lit.start, lit.end, lit.line, why)


# -- the rewrite ----------------------------------------------------------------------------


def _uniform_value(lit: Literal) -> float | int:
    assert lit.value is not None
    return float(np.float32(lit.value)) if lit.kind == FLOAT else int(lit.value)


def tweak_source(code: str, tag: str = "") -> TweakSource:
    """``code`` with every tweakable literal replaced by a uniform ``_sb_lit_<tag><n>``.

    The declarations (``uniform float _sb_lit_0; ...``) go on the line of the first
    top-level code token, so every line keeps its number. ``tag`` keeps the names of two
    stages of one program apart (``"v"``, ``"f"``): a vertex and a fragment shader
    declaring the same uniform would share it. Raises ``ScanError`` on an unterminated
    comment.
    """
    _, found, at = _scanned(code)
    literals = tuple(lit for lit in found if lit.tweakable)
    if not literals:
        return TweakSource(code, {}, ())
    uniforms: dict[str, tuple[str, float | int]] = {}
    for n, lit in enumerate(literals):
        uniforms[f"{LITERAL_PREFIX}{tag}{n}"] = (lit.kind, _uniform_value(lit))
    decls = "".join(f"uniform {kind} {name}; " for name, (kind, _) in uniforms.items())
    parts: list[str] = []
    pos = 0
    inserted = False
    for name, lit in zip(uniforms, literals, strict=True):
        if not inserted and at <= lit.start:
            parts += [code[pos:at], decls]
            pos, inserted = at, True
        parts += [code[pos : lit.start], name]
        pos = lit.end
    if not inserted:  # pragma: no cover - a tweakable literal always follows the place
        parts += [code[pos:at], decls]
        pos = at
    parts.append(code[pos:])
    return TweakSource("".join(parts), uniforms, literals)


def tweak_values(code: str, tag: str = "") -> dict[str, float | int]:
    """The values of ``tweak_source(code, tag)``'s uniforms (without the rewrite)."""
    literals = [lit for lit in find_literals(code) if lit.tweakable]
    return {f"{LITERAL_PREFIX}{tag}{n}": _uniform_value(lit) for n, lit in enumerate(literals)}


# -- the diff -------------------------------------------------------------------------------


def _same_value(a: Literal, b: Literal) -> bool:
    if a.kind == FLOAT and a.value is not None and b.value is not None:
        with np.errstate(over="ignore"):
            return bool(np.float32(a.value) == np.float32(b.value))
    return a.value == b.value


def _structure_difference(old: Sequence[Token], new: Sequence[Token]) -> str:
    """Empty when the token streams match but for numbers; else where they first differ."""
    for a, b in zip(old, new, strict=False):
        if a.kind == PP and b.kind == PP and a.text != b.text:
            return f"line {b.line}: a preprocessor line changed"
        if a.kind != b.kind or (a.kind != NUMBER and a.text != b.text):
            return f"line {b.line}: the code changed, not only numbers"
    if len(old) != len(new):
        line = new[len(old)].line if len(new) > len(old) else (new[-1].line if new else 1)
        return f"line {line}: the code changed, not only numbers"
    return ""


def diff_literals(old: str, new: str, tag: str = "") -> LiteralDiff:
    """Whether ``new`` differs from ``old`` only in tweakable literals, and which.

    ``values`` holds every tweak uniform's value for ``new`` (named as by
    ``tweak_source(old, tag)``, whose program the values are for).
    """
    try:
        old_tokens, old_lits, _ = _scanned(old)
        new_tokens, new_lits, _ = _scanned(new)
    except ScanError as exc:
        return LiteralDiff(False, reason=f"line {exc.line}: {exc}")
    problem = _structure_difference(old_tokens, new_tokens)
    if problem:
        return LiteralDiff(False, reason=problem)
    changes: list[LiteralChange] = []
    values: dict[str, float | int] = {}
    n = 0
    for a, b in zip(old_lits, new_lits, strict=True):
        name = f"{LITERAL_PREFIX}{tag}{n}"
        if a.tweakable:
            n += 1
        if a.kind != b.kind:
            return LiteralDiff(
                False,
                reason=f"line {b.line}: {a.text} -> {b.text} changes its type ({a.kind} "
                f"to {b.kind})",
            )
        if _same_value(a, b):
            if a.tweakable:
                values[name] = _uniform_value(b)
            continue
        why = a.blocked or b.blocked
        if why:
            return LiteralDiff(False, reason=f"line {b.line}: {a.text} -> {b.text} is {why}")
        changes.append(LiteralChange(name, a, b))
        values[name] = _uniform_value(b)
    return LiteralDiff(True, tuple(changes), "", values)


# -- scrubbing (dragging a number in an editor) -----------------------------------------------


def number_at(line: str, column: int) -> tuple[int, int] | None:
    """The ``(start, end)`` columns of the numeric literal of ``line`` at ``column`` (0-based;
    a column just after the number counts), or None when there is none."""
    try:
        tokens = tokenize(line)
    except ScanError:
        return None
    for t in tokens:
        if t.kind == NUMBER and t.start <= column <= t.end:
            return t.start, t.end
    return None


def scrub_literal(text: str, steps: int) -> str:
    """``text`` (a GLSL numeric literal) moved by ``steps`` steps of its last digit.

    The spelling is kept: its kind and suffix (``2u`` stays a uint, ``1.5f`` a float with
    ``f``), its decimals (``0.85`` moves by 0.01), hex as hex, an exponent as it is (the
    mantissa moves). A literal has no sign in GLSL (``-`` is an operator), so the value
    stops at 0: crossing it would change the code, not only the number.
    """
    kind = _kind(text)
    low = text.lower()
    if kind in (FLOAT, DOUBLE):
        suffix = text[len(low.rstrip("lf")) :] if low.endswith(("f", "lf")) else ""
        body = text[: len(text) - len(suffix)]
        mantissa, e, exponent = body.partition("e") if "e" in body else body.partition("E")
        decimals = len(mantissa.split(".", 1)[1]) if "." in mantissa else 0
        decimals = max(decimals, 1)
        value = max(0.0, float(mantissa) + steps * 10.0**-decimals)
        return f"{value:.{decimals}f}{e}{exponent}{suffix}"
    suffix = text[-1] if low.endswith("u") else ""
    digits = text[: len(text) - len(suffix)]
    value = _value(text, kind)
    if value is None:
        return text
    new = max(0, value + steps)
    if digits.lower().startswith("0x"):
        upper = any(c.isupper() for c in digits[2:])
        return f"{digits[:2]}{new:X}{suffix}" if upper else f"{digits[:2]}{new:x}{suffix}"
    if len(digits) > 1 and digits.startswith("0"):
        return f"0{new:o}{suffix}"
    return f"{new}{suffix}"
