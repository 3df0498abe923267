"""Every code block of README.md and the documentation pages (docs/*.md, docs/guide/*.md, docs/campaigns/README.md)
is run or parsed, so that none of them rots; not those of docs/records/, whose records keep the commands of their
day. A block is a fenced Markdown block, checked by its language:

- ```python: compiled (ast.parse), then run in a fresh Python process, in a folder that holds `my.toml`, a tiny
  patch (TINY_CONFIG: 178 particles without gravity at a = 1e7 m, where an orbit takes 17 simulated minutes and
  about a second of CPU), and `runs/a`, a finished run of it, except for a block that makes a
  `Simulation(` (it writes runs/a itself). A block after the line `<!-- parse-only: WHY -->` is not run: its
  imports are, every name it reads must be imported or assigned in it, and every call of a ringlmp function or
  class, or of a method of an object a ringlmp call returned, must bind to its signature (inspect.signature().bind).
- ```bash and ```sh: every `ringlmp` command (one a line; also after `&&`, `;`, `|` or `do`) is parsed by ringlmp's
  own parser, ringlmp.cli.build_parser().parse_args, and not run. Convention: a block writes an example value
  where a value goes (runs/a, my.toml, 0.5); a stand-in in capitals (DIR, D) only where any string is valid, as
  argparse takes it as it is; `[...]` marks an optional part, parsed with the rest (the brackets dropped).
- ```toml: read by tomllib; a campaign file (a [campaign] or [sweep] table) loads through
  ringlmp.campaign.from_mapping (every statepoint validated), any other a config, or part of one, through
  ringlmp.config.from_dict.
- A block without a language, or ```text, is text (a file layout, printed output, a deck template).
"""

from __future__ import annotations

import ast
import builtins
import importlib
import inspect
import os
import re
import shlex
import subprocess
import sys
import textwrap
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

import ringlmp
from ringlmp import campaign, config
from ringlmp.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "docs" / "guide").glob("*.md")),
         ROOT / "docs" / "campaigns" / "README.md"]
TEXT_LANGUAGES = ("", "text")
FENCE = re.compile(r"^\s*```(?P<language>[\w+-]*)[^`]*$")  # an info string may follow the language
PARSE_ONLY = re.compile(r"^\s*<!--\s*parse-only:\s*(?P<why>.+?)\s*-->\s*$")
TINY_CONFIG = """\
[planet]
orbit_radius = 1.0e7      # an orbit of 1,016 s: 13,800 contact steps
[patch]
size_m = [20.0, 20.0]     # 178 particles
[gravity]
enabled = false
[run]
orbits = 0.5
"""


@dataclass(frozen=True)
class Block:
    """One fenced code block of a page: its language, its text and, if it is marked parse-only, why."""

    page: Path
    line: int  # the opening fence's, counted from 1
    language: str
    code: str
    parse_only: str | None

    def __str__(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def code_blocks(page: Path) -> list[Block]:
    """The fenced code blocks of a Markdown page, dedented to their fence."""
    lines = page.read_text().splitlines()
    blocks, index = [], 0
    while index < len(lines):
        fence = FENCE.match(lines[index])
        if fence is None:
            index += 1
            continue
        end = next(j for j in range(index + 1, len(lines)) if lines[j].strip() == "```")
        marker = PARSE_ONLY.match(lines[index - 1]) if index else None
        code = textwrap.dedent("\n".join(lines[index + 1:end]))
        blocks.append(Block(page, index + 1, fence["language"].lower(), code, marker["why"] if marker else None))
        index = end + 1
    return blocks


BLOCKS = [block for page in PAGES for block in code_blocks(page)]


def blocks_of(*languages: str) -> list:
    return [pytest.param(block, id=str(block)) for block in BLOCKS if block.language in languages]


# --- python: run, or parse-only checks ---------------------------------------------------------------------------

class _Made:
    """An object of the ringlmp class `cls`, as a name of a parse-only block holds it."""

    def __init__(self, cls: type):
        self.cls = cls


def _is_ringlmp(target) -> bool:
    name = target.__name__ if inspect.ismodule(target) else getattr(target, "__module__", None) or ""
    return name == "ringlmp" or name.startswith("ringlmp.")


def _returned(function) -> _Made | None:
    """What a ringlmp function's return annotation says it returns, if that is a class."""
    try:
        annotation = inspect.signature(function, eval_str=True).return_annotation
    except (NameError, TypeError, ValueError):  # an annotation that names what only a type checker imports
        return None
    return _Made(annotation) if inspect.isclass(annotation) and annotation is not inspect.Signature.empty else None


def _resolve(node: ast.expr, names: dict):
    """The object an expression of a parse-only block stands for: a module, function or class reached from its
    imports, a _Made for what a ringlmp call returns, None when unknown."""
    if isinstance(node, ast.Name):
        return names.get(node.id)
    if isinstance(node, ast.Attribute):
        owner = _resolve(node.value, names)
        if owner is None:
            return None
        if isinstance(owner, _Made):  # an attribute the object may set itself (a dataclass field, results)
            return getattr(owner.cls, node.attr, None)
        assert hasattr(owner, node.attr), f"{ast.unparse(node)}: {owner!r} has no attribute {node.attr!r}"
        return getattr(owner, node.attr)
    if isinstance(node, ast.Call):
        target = _resolve(node.func, names)
        if inspect.isclass(target):
            return _Made(target)
        if callable(target) and _is_ringlmp(target):
            return _returned(target)
    return None


def _signature(call: ast.Call, names: dict) -> inspect.Signature | None:
    """The signature a call of a parse-only block binds to: None for a callee that is not ringlmp's or unknown."""
    if isinstance(call.func, ast.Attribute):
        owner = _resolve(call.func.value, names)
        if isinstance(owner, _Made):
            static = inspect.getattr_static(owner.cls, call.func.attr, None)
            assert static is not None, f"{ast.unparse(call.func)}: {owner.cls.__name__} has no {call.func.attr!r}"
            signature = inspect.signature(getattr(owner.cls, call.func.attr))
            if isinstance(static, (staticmethod, classmethod)):
                return signature
            return signature.replace(parameters=list(signature.parameters.values())[1:])  # self
    target = _resolve(call.func, names)
    return inspect.signature(target) if callable(target) and _is_ringlmp(target) else None


def _own_nodes(statement: ast.stmt):
    """The expression nodes of a statement, not those of the statements it holds."""
    stack = [child for child in ast.iter_child_nodes(statement) if not isinstance(child, ast.stmt)]
    while stack:
        node = stack.pop()
        yield node
        stack.extend(child for child in ast.iter_child_nodes(node) if not isinstance(child, ast.stmt))


def _bind(statement: ast.stmt, names: dict) -> None:
    """Import what an import statement names (ImportError if it does not exist); remember what an assignment or a
    `with ... as` holds."""
    if isinstance(statement, ast.Import):
        for alias in statement.names:
            module = importlib.import_module(alias.name)
            names[alias.asname or alias.name.partition(".")[0]] = module if alias.asname else \
                importlib.import_module(alias.name.partition(".")[0])
    elif isinstance(statement, ast.ImportFrom):
        module = importlib.import_module(statement.module)
        for alias in statement.names:
            names[alias.asname or alias.name] = getattr(module, alias.name) if hasattr(module, alias.name) else \
                importlib.import_module(f"{statement.module}.{alias.name}")
    elif isinstance(statement, ast.Assign) and len(statement.targets) == 1 and isinstance(statement.targets[0],
                                                                                             ast.Name):
        names[statement.targets[0].id] = _resolve(statement.value, names)
    elif isinstance(statement, (ast.With, ast.AsyncWith)):
        for item in statement.items:
            if isinstance(item.optional_vars, ast.Name):
                names[item.optional_vars.id] = _resolve(item.context_expr, names)


def _check_calls(statements: list[ast.stmt], names: dict) -> None:
    for statement in statements:
        for node in _own_nodes(statement):
            if not isinstance(node, ast.Call):
                continue
            signature = _signature(node, names)
            if signature is None or any(isinstance(arg, ast.Starred) for arg in node.args) or \
                    any(keyword.arg is None for keyword in node.keywords):
                continue
            try:
                signature.bind(*node.args, **{keyword.arg: keyword.value for keyword in node.keywords})
            except TypeError as err:
                raise AssertionError(f"{ast.unparse(node)}: {err} (signature {signature})") from None
        _bind(statement, names)
        for field in ("body", "orelse", "finalbody"):
            _check_calls(getattr(statement, field, []), names)
        for handler in getattr(statement, "handlers", []):
            _check_calls(handler.body, names)


def check_statically(tree: ast.Module) -> None:
    """A parse-only block's checks: its imports, its names, its calls of ringlmp (AssertionError or ImportError)."""
    bound = set(dir(builtins))
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and not isinstance(node.ctx, ast.Load):
            bound.add(node.id)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            bound.update((alias.asname or alias.name).partition(".")[0] for alias in node.names)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            bound.add(node.name)
        elif isinstance(node, ast.arg):
            bound.add(node.arg)
    unbound = sorted({node.id for node in ast.walk(tree) if isinstance(node, ast.Name) and node.id not in bound})
    assert not unbound, f"names neither imported nor assigned: {unbound}"
    _check_calls(tree.body, {})


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """A folder with TINY_CONFIG as my.toml and its finished run as runs/a."""
    folder = tmp_path_factory.mktemp("tiny")
    (folder / "my.toml").write_text(TINY_CONFIG)
    with ringlmp.Simulation(ringlmp.load(folder / "my.toml"), folder / "runs" / "a", progress=False) as sim:
        sim.run()
    return folder


@pytest.mark.parametrize("block", blocks_of("python"))
def test_python_block_runs(block, tiny_run, tmp_path):
    tree = ast.parse(block.code, str(block))
    if block.parse_only:
        check_statically(tree)
        return
    (tmp_path / "my.toml").write_text(TINY_CONFIG)
    if "Simulation(" not in block.code:
        (tmp_path / "runs").mkdir()
        (tmp_path / "runs" / "a").symlink_to(tiny_run / "runs" / "a", target_is_directory=True)
    # a fresh process, as a reader's: nothing this test process imported helps the block
    environment = {**os.environ, "PYTHONPATH": str(Path(ringlmp.__file__).parents[1]), "MPLBACKEND": "Agg"}
    result = subprocess.run([sys.executable, "-c", block.code], cwd=tmp_path, capture_output=True, text=True,
                            timeout=300, env=environment)
    assert result.returncode == 0, f"{block}:\n{result.stderr[-3000:]}"


def test_the_parse_only_checks_catch_a_wrong_call_a_missing_name_and_a_missing_import():
    check_statically(ast.parse("import ringlmp\nconfig = ringlmp.load('my.toml')\nconfig.replace(run={})\n"
                               "with ringlmp.Simulation(config, 'runs/a') as sim:\n    sim.run(more_orbits=1)"))
    for code in ("import ringlmp\nringlmp.load('a.toml', 'b', 'c')",  # too many arguments
                 "import ringlmp\nringlmp.from_dict(mapping={})",  # a keyword it does not take
                 "import ringlmp\nringlmp.no_such_function()",
                 "from ringlmp.analysis import NoSuchAnalysis",
                 "import ringlmp\nringlmp.Simulation(config, 'runs/a')",  # config never assigned
                 "import ringlmp\nconfig = ringlmp.load('my.toml')\nconfig.no_such_method()",
                 "import ringlmp\nwith ringlmp.Simulation(ringlmp.load('a'), 'b') as sim:\n    sim.state(1)"):
        with pytest.raises((AssertionError, ImportError)):
            check_statically(ast.parse(code))


# --- bash: parsed by the CLI's parser -----------------------------------------------------------------------------

SHELL_OPERATORS = ("&&", "||", ";", "|", "&", "(", ")")
SHELL_PREFIXES = ("do", "then", "else", "time", "exec", "nohup")


def _without_optional_brackets(words: list[str]) -> list[str]:
    """`[--frames 10:50:5]` -> `--frames 10:50:5`; a bracket inside a word (`size_lambda=[2,2]`) stays."""
    kept, depth = [], 0
    for word in words:
        if word.startswith("["):
            depth, word = depth + 1, word[1:]
        if depth and word.endswith("]"):
            depth, word = depth - 1, word[:-1]
        if word:
            kept.append(word)
    return kept


def ringlmp_commands(code: str) -> list[list[str]]:
    """The arguments of every `ringlmp` command of a shell block (comments, continued lines, `&&`, `;`, `|`,
    `VAR=value` prefixes and `do`/`time` understood)."""
    commands = []
    for line in code.replace("\\\n", " ").splitlines():
        lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
        lexer.whitespace_split = True
        words = []
        for token in [*lexer, ";"]:
            if token not in SHELL_OPERATORS:
                words.append(token)
                continue
            while words and (words[0] in SHELL_PREFIXES or re.match(r"^\w+=", words[0])):
                words.pop(0)
            if words and Path(words[0]).name == "ringlmp":
                commands.append(_without_optional_brackets(words[1:]))
            words = []
    return commands


def test_shell_commands_are_found_with_their_words():
    code = ("pip install \".[test]\" && ringlmp run   # a comment\ncd x && for c in a b; do venv/bin/ringlmp sweep "
            "status $c.toml; done\nRINGLMP_DEBUG=1 ringlmp analyze runs/a [--frames 10:50:5] --set \\\n"
            "  patch.size_lambda=[2,2]\nlmp -in in.lmp")
    assert ringlmp_commands(code) == [["run"], ["sweep", "status", "$c.toml"],
                                      ["analyze", "runs/a", "--frames", "10:50:5", "--set", "patch.size_lambda=[2,2]"]]


@pytest.mark.parametrize("block", blocks_of("bash", "sh"))
def test_shell_block_parses(block, capsys):
    parser = build_parser()
    for words in ringlmp_commands(block.code):
        try:
            parser.parse_args(words)
        except SystemExit as exit:  # argparse's way out: 0 after --version or --help, 2 on a usage error
            assert exit.code == 0, f"{block}: ringlmp {shlex.join(words)}: {capsys.readouterr().err.strip()}"


# --- toml: read, and loaded as a config or a campaign -----------------------------------------------------------

@pytest.mark.parametrize("block", blocks_of("toml"))
def test_toml_block_loads(block, tmp_path):
    data = tomllib.loads(block.code)
    if data.keys() & {"campaign", "sweep"}:
        campaign.from_mapping(data, source=tmp_path / "campaign.toml", check_plans=False)
    else:
        config.from_dict(data, base_dir=tmp_path)


def test_every_block_is_checked_by_its_language():
    checked = ("python", "bash", "sh", "toml", *TEXT_LANGUAGES)
    assert [str(block) for block in BLOCKS if block.language not in checked] == []
    assert [str(block) for block in BLOCKS if block.parse_only and block.language != "python"] == []
    assert {"python", "bash", "toml"} <= {block.language for block in BLOCKS}
