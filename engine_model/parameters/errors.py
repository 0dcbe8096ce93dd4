"""Errors of the configuration layer.

Every problem found in an input file becomes one line that names

* the file (or ``--set`` for the command line, ``override`` for calls from Python),
  with the line number where it can be found,
* the key as a dotted path (``geometry.bore``) or the row of a table,
* the offending value, in the unit it was written in,
* what is allowed,

for example::

    default_engine.toml:41: geometry.bore = -140 mm is outside its bounds [50, 500] mm
    scenario.toml:12: models.friction = 'detaild' is not allowed (choose one of: mean_fmep, detailed; did you mean 'detailed'?)
    my_engine.toml:7: unknown key 'geometry.boer' (did you mean 'geometry.bore'?)

A reader collects all problems of a file and raises them together as one
:class:`ConfigError`, one problem per line, so that a user fixes a file in one go.
Questionable but usable values (an unusually short connecting rod, say) are
reported as :class:`ConfigWarning` instead.
"""
from __future__ import annotations

import difflib
import math
import warnings


class ConfigError(ValueError):
    """One or more problems in an input file; ``problems`` lists them, one per line."""

    def __init__(self, problems):
        if isinstance(problems, str):
            problems = [problems]
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class ConfigWarning(UserWarning):
    """A value that is accepted but unusual (the message says why)."""


def did_you_mean(word, candidates, n=3, cutoff=0.6) -> str:
    """'did you mean 'x'?' (or 'did you mean one of 'x', 'y'?') or '' when nothing is close."""
    word = str(word)
    scored = []
    for c in candidates:
        m = difflib.SequenceMatcher(None, word, c)
        if m.real_quick_ratio() >= cutoff and m.quick_ratio() >= cutoff:
            r = m.ratio()
            if r >= cutoff:
                scored.append((r, c))
    if not scored:
        return ""
    scored.sort(key=lambda rc: (-rc[0], rc[1]))
    best = scored[0][0]
    # name only the clear winners: those within 0.05 of the best match
    close = [c for r, c in scored[:n] if r >= best - 0.05]
    if len(close) == 1:
        return f"did you mean '{close[0]}'?"
    return "did you mean one of " + ", ".join(f"'{c}'" for c in close) + "?"


def show(value) -> str:
    """A value as it appears in a message: numbers compactly, strings quoted, long things cut."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.12g}"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple)):
        text = "[" + ", ".join(show(v) for v in value) + "]"
    elif isinstance(value, dict):
        text = "{" + ", ".join(f"{k} = {show(v)}" for k, v in value.items()) + "}"
    else:
        text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


class Problems:
    """Collects the problems of one input (``origin``: the file's name, or ``--set``).

    ``lines`` maps dotted keys to line numbers in the file (where known), so each
    message can point at its line.
    """

    def __init__(self, origin: str, lines: dict | None = None):
        self.origin = origin
        self.lines = lines or {}
        self.items: list[str] = []
        self.warnings: list[str] = []

    def _where(self, key):
        line = self.lines.get(key) if key else None
        if line is None and key:
            # a key inside a leaf (geometry.bore.unit) points at the leaf's line
            parts = key.split(".")
            while parts and line is None:
                parts.pop()
                line = self.lines.get(".".join(parts))
        return f"{self.origin}:{line}" if line else self.origin

    def add(self, key, message):
        """A problem at ``key`` (dotted path, or None for the whole file)."""
        self.items.append(f"{self._where(key)}: {message}")

    def value(self, key, value, unit, what):
        """'<key> = <value> <unit> <what>'."""
        u = f" {unit}" if unit and unit != "1" else ""
        self.add(key, f"{key} = {show(value)}{u} {what}")

    def unknown(self, key, candidates, value=None):
        hint = did_you_mean(key, candidates)
        shown = "" if value is None else f" = {show(value)}"
        self.add(key, f"unknown key '{key}'{shown}" + (f" ({hint})" if hint else ""))

    def missing(self, key, what="is required"):
        self.add(None, f"missing key '{key}' ({what})")

    def choice(self, key, value, allowed):
        hint = did_you_mean(value, allowed) if isinstance(value, str) else ""
        extra = f"; {hint}" if hint else ""
        self.add(key, f"{key} = {show(value)} is not allowed "
                      f"(choose one of: {', '.join(map(str, allowed))}{extra})")

    def warn(self, key, message):
        self.warnings.append(f"{self._where(key)}: {message}")

    def __bool__(self):
        return bool(self.items)

    def extend(self, lines):
        self.items.extend(lines)

    def raise_if_any(self):
        if self.items:
            raise ConfigError(self.items)

    def emit_warnings(self, stacklevel=3):
        for w in self.warnings:
            warnings.warn(w, ConfigWarning, stacklevel=stacklevel)


# ---------------------------------------------------------------- line numbers

_BARE = r"[A-Za-z0-9_-]+"
_QUOTED = r"\"(?:[^\"\\]|\\.)*\"|'[^']*'"
_KEY = rf"(?:{_BARE}|{_QUOTED})"
_DOTTED = rf"{_KEY}(?:\s*\.\s*{_KEY})*"


def _split_key(text):
    import re

    parts = []
    for m in re.finditer(_KEY, text):
        k = m.group(0)
        if k[0] in "\"'":
            k = k[1:-1]
        parts.append(k)
    return parts


def key_lines(text: str) -> dict:
    """Dotted key -> line number (1-based) for the keys and table headers of a TOML text.

    Only for pointing messages at lines: it follows ``[table]`` headers and
    ``a.b = ...`` assignments and skips the inside of multi-line arrays and strings;
    keys inside inline tables point at the line of their table.
    """
    import re

    header_re = re.compile(rf"^\s*\[\[?\s*({_DOTTED})\s*\]\]?\s*(#.*)?$")
    assign_re = re.compile(rf"^\s*({_DOTTED})\s*=")
    out: dict = {}
    prefix: list = []
    depth = 0  # open brackets of a multi-line value
    in_ml_string = None
    for lineno, line in enumerate(text.splitlines(), start=1):
        if in_ml_string:
            if line.count(in_ml_string) % 2 == 1:
                in_ml_string = None
            continue
        if depth == 0:
            m = header_re.match(line)
            if m:
                prefix = _split_key(m.group(1))
                out.setdefault(".".join(prefix), lineno)
                continue
            m = assign_re.match(line)
            if m:
                full = ".".join(prefix + _split_key(m.group(1)))
                out.setdefault(full, lineno)
                line = line[m.end():]
        for quote in ('"""', "'''"):
            if line.count(quote) % 2 == 1:
                in_ml_string = quote
                line = line.split(quote)[0]
        # bracket depth outside strings and comments
        stripped = re.sub(_QUOTED, "", line).split("#")[0]
        depth += stripped.count("[") + stripped.count("{") - stripped.count("]") - stripped.count("}")
        depth = max(depth, 0)
    return out
