"""Checks that the Markdown docs (README.md, docs/*.md) say what is true: every relative link
and anchor resolves, every flag of the project's commands in a shell block exists.

Each check takes the checkout's root and returns its problems as `FILE:LINE: what` lines (an
empty list: all is well), so a test can run it on the tree and on a broken copy alike."""

from __future__ import annotations

import argparse
import ast
import contextlib
import inspect
import io
import re
import shlex
import urllib.parse
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

COMMANDS = ("hauv-sitl", "hauv-gcs", "hauv-sim", "hauv-autopilot")
SHELL_LANGS = {"sh", "bash", "console", "shell", "shell-session", "zsh"}
_FENCE = re.compile(r"^\s*(`{3,}|~{3,})\s*([\w+-]*)")
_LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_REF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+\"[^\"]*\")?\s*$")
_HEADING = re.compile(r"^\s{0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
_HTML_ANCHOR = re.compile(r"<a\s+(?:name|id)=\"([^\"]+)\"")
_SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def docs(root: Path) -> list[Path]:
    """The Markdown files checked: README.md and docs/*.md."""
    return [p for p in [root / "README.md", *sorted((root / "docs").glob("*.md"))]
            if p.is_file()]


@dataclass
class Block:
    """A fenced code block: its info string's language and its lines with their numbers."""

    lang: str
    lines: list[tuple[int, str]] = field(default_factory=list)


def split(text: str) -> tuple[list[tuple[int, str]], list[Block]]:
    """A document's prose lines (outside code blocks) and its fenced code blocks."""
    prose: list[tuple[int, str]] = []
    blocks: list[Block] = []
    fence: str | None = None
    for k, line in enumerate(text.splitlines(), 1):
        m = _FENCE.match(line)
        if fence is None and m:
            fence = m.group(1)
            blocks.append(Block(m.group(2).lower()))
        elif fence is not None and line.strip().startswith(fence[0] * len(fence)) \
                and not line.strip().strip(fence[0]):
            fence = None
        elif fence is not None:
            blocks[-1].lines.append((k, line))
        else:
            prose.append((k, line))
    return prose, blocks


def github_slug(heading: str) -> str:
    """The anchor GitHub makes of a heading's text: links as their text, lower case,
    everything but letters, digits, spaces, - and _ dropped, spaces as -."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)
    text = re.sub(r"<[^>]+>", "", text).lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(text: str) -> set[str]:
    """Every anchor of a document: its headings' (a repeat gets -1, -2, ...) and HTML ones."""
    prose, _ = split(text)
    out: set[str] = set()
    seen: dict[str, int] = {}
    for _, line in prose:
        out.update(_HTML_ANCHOR.findall(line))
        m = _HEADING.match(line)
        if not m:
            continue
        s = github_slug(m.group(2))
        n = seen.get(s, 0)
        seen[s] = n + 1
        out.add(s if n == 0 else f"{s}-{n}")
    return out


def _targets(line: str) -> list[str]:
    line = re.sub(r"(`+).*?\1", "", line)  # code spans are not links
    return _LINK.findall(line) + _REF.findall(line)


def link_problems(root: Path) -> list[str]:
    """Every relative link of README.md and docs/*.md whose file or anchor does not exist."""
    problems: list[str] = []
    cache: dict[Path, set[str]] = {}
    for doc in docs(root):
        prose, _ = split(doc.read_text(encoding="utf-8"))
        rel = doc.relative_to(root)
        for k, line in prose:
            for target in _targets(line):
                if _SCHEME.match(target):
                    continue  # http:, https:, mailto:
                path, _, anchor = target.partition("#")
                dest = doc if not path else (doc.parent / urllib.parse.unquote(path))
                if not dest.exists():
                    problems.append(f"{rel}:{k}: {target}: no such file")
                    continue
                if not anchor or dest.suffix.lower() != ".md":
                    continue
                if dest not in cache:
                    cache[dest] = anchors(dest.read_text(encoding="utf-8"))
                if urllib.parse.unquote(anchor).lower() not in cache[dest]:
                    problems.append(f"{rel}:{k}: {target}: no heading makes #{anchor}")
    return problems


# --- flags ---------------------------------------------------------------------------------

class _CaughtError(Exception):
    def __init__(self, parser: argparse.ArgumentParser) -> None:
        self.parser = parser


@contextlib.contextmanager
def _catching() -> Iterator[None]:
    """parse_known_args raises _CaughtError with its parser: a main builds its parser and stops."""
    real = argparse.ArgumentParser.parse_known_args

    def caught(self: argparse.ArgumentParser, *a: object, **k: object) -> None:
        raise _CaughtError(self)

    argparse.ArgumentParser.parse_known_args = caught  # type: ignore[assignment]
    try:
        yield
    finally:
        argparse.ArgumentParser.parse_known_args = real  # type: ignore[method-assign]


def parser_of(main: Callable[[list[str]], int], argv: list[str]) -> argparse.ArgumentParser:
    """The parser `main(argv)` reads its arguments with (built in process, nothing run)."""
    with _catching(), contextlib.redirect_stdout(io.StringIO()):
        try:
            main(argv)
        except _CaughtError as c:
            return c.parser
    raise AssertionError(f"{main.__module__}.{main.__name__}({argv}) parsed no arguments")


def dispatch_words(main: Callable) -> list[str]:
    """The words a main hands to another command (`if argv[:1] == ["bench"]:`)."""
    tree = ast.parse(inspect.getsource(main).lstrip())
    words = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare) and len(node.comparators) == 1:
            c = node.comparators[0]
            if isinstance(c, ast.List) and len(c.elts) == 1 \
                    and isinstance(c.elts[0], ast.Constant) and isinstance(c.elts[0].value, str):
                words.append(c.elts[0].value)
    return words


def entry_points() -> dict[str, tuple[Callable[[list[str]], int], ...]]:
    """Each command's main (pyproject's [project.scripts]), then the mains it hands its
    arguments to whose dispatch words are its own (hauv-sim's: sim.cli's `plot`)."""
    from autopilot.cli import main as autopilot_main
    from gcs.cli import main as gcs_main
    from sim.cli import main as sim_cli_main
    from sitl.cli import main as sitl_main
    from sitl.cli import sim_main
    return {"hauv-sitl": (sitl_main,), "hauv-gcs": (gcs_main,),
            "hauv-sim": (sim_main, sim_cli_main), "hauv-autopilot": (autopilot_main,)}


class Commands:
    """The argparse parsers of the project's commands and subcommands, built once."""

    def __init__(self) -> None:
        self.mains = {name: fns[0] for name, fns in entry_points().items()}
        self.words = {name: [w for f in fns for w in dispatch_words(f)]
                      for name, fns in entry_points().items()}
        self._parsers: dict[tuple[str, str], argparse.ArgumentParser] = {}

    def parser(self, command: str, word: str) -> argparse.ArgumentParser:
        key = (command, word)
        if key not in self._parsers:
            self._parsers[key] = parser_of(self.mains[command], [word] if word else [])
        return self._parsers[key]


def _subparsers(p: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    out: dict[str, argparse.ArgumentParser] = {}
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            out.update(a.choices)
    return out


_NUMBER = re.compile(r"^-\d|^-\.\d")
_PREFIX = {"time", "nohup", "exec", "sudo", "env", "command", "(", "{", "!"}
_SEPARATORS = {"&&", "||", ";", "|", "&", ";;", "(", ")", "|&"}


def _segments(command_line: str) -> list[list[str]]:
    """The simple commands of a shell line, as their words (in a usage line, one with
    [optional] parts, `|` is an alternative, not a pipe)."""
    if "[" in command_line:
        command_line = command_line.replace("|", " ")
    try:
        lex = shlex.shlex(command_line, posix=True, punctuation_chars=True)
        lex.whitespace_split = True
        words = list(lex)
    except ValueError:  # unbalanced quotes: as the words it shows
        words = command_line.split()
    out, cur = [], []
    for w in words:
        if w in _SEPARATORS:
            out.append(cur)
            cur = []
        else:
            cur.append(w)
    out.append(cur)
    return [s for s in out if s]


def shell_lines(doc: Path) -> list[tuple[int, str]]:
    """(line number, command line) of each line of the project's commands in a shell block
    (sh, bash, console, shell) or in an unlabelled block whose line starts with one;
    continued lines (trailing backslash) joined, a console prompt ($ ) dropped."""
    _, blocks = split(doc.read_text(encoding="utf-8"))
    out: list[tuple[int, str]] = []
    for b in blocks:
        if b.lang not in SHELL_LANGS and b.lang != "":
            continue
        joined: list[tuple[int, str]] = []
        pending: tuple[int, str] | None = None
        for k, line in b.lines:
            text = line.rstrip()
            if pending is not None:
                text = pending[1] + " " + text.lstrip()
                k = pending[0]
            if text.endswith("\\"):
                pending = (k, text[:-1])
                continue
            pending = None
            joined.append((k, text))
        if pending is not None:
            joined.append(pending)
        for k, text in joined:
            text = re.sub(r"^\s*(\$|%|>>>|\(venv\)\s*\$)\s+", "", text)
            first = text.split()[:1]
            if b.lang == "" and not (first and first[0] in COMMANDS):
                continue
            if any(c in text for c in COMMANDS):
                out.append((k, text))
    return out


def _check(cmds: Commands, words: list[str]) -> list[str]:
    """What in one invocation (the command's words after its name) its parsers do not
    have: each unknown flag."""
    command, rest = words[0], words[1:]
    word = rest[0] if rest and rest[0] in cmds.words[command] else ""
    if word:
        rest = rest[1:]
    p = cmds.parser(command, word)
    where = " ".join(filter(None, (command, word)))
    bad = []
    for tok in rest:
        tok = tok.strip("[]")
        if tok == "--":
            break
        if tok.startswith("-") and len(tok) > 1 and not _NUMBER.match(tok):
            flag = tok.split("=", 1)[0]
            if flag not in p._option_string_actions:
                bad.append(f"{where}: {flag} is not a flag of `{p.prog} --help`")
        elif tok in _subparsers(p):
            p = _subparsers(p)[tok]
            where = p.prog
    return bad


def code_spans(doc: Path) -> list[tuple[int, str]]:
    """(line number, text) of each inline code span of the prose that starts with one of
    the project's commands (`hauv-sitl --world FILE`)."""
    prose, _ = split(doc.read_text(encoding="utf-8"))
    return [(k, span) for k, line in prose for span in re.findall(r"`([^`]+)`", line)
            if span.split()[:1] and span.split()[0] in COMMANDS]


def flag_problems(root: Path, cmds: Commands | None = None) -> list[str]:
    """Every flag of hauv-sitl, hauv-gcs, hauv-sim or hauv-autopilot in a shell block (or an
    inline code span that starts with the command) of README.md or docs/*.md that the
    command (or its subcommand) does not have."""
    cmds = cmds or Commands()
    problems = []
    for doc in docs(root):
        rel = doc.relative_to(root)
        for k, line in shell_lines(doc) + code_spans(doc):
            for seg in _segments(line):
                while seg and (seg[0] in _PREFIX or re.match(r"^\w+=", seg[0])):
                    seg = seg[1:]
                if seg and seg[0] in COMMANDS:
                    problems += [f"{rel}:{k}: {why}" for why in _check(cmds, seg)]
    return problems
