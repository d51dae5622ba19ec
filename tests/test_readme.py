"""The README is the front door and docs/ the rooms behind it: what they show must exist.

- the README's two marked commands are one line each, and the test command is what CI runs;
- the README fits on a few screens (at most 250 lines);
- every relative link and anchor in README.md and docs/*.md resolves;
- every ``python -m MODULE`` they show can be run (the module exists and answers ``--help``);
- every ``airsusp-fmu SUBCOMMAND`` they show is in the command's parser, with every ``--option`` given;
- every ``airsusp_fmu.`` dotted name and every file path (``tests/...``, ``benchmarks/...``) they name exists.

Anchors are the ones a code host makes from a heading: lower case, punctuation dropped, spaces as
hyphens, a repeated heading numbered -1, -2, ...
"""
from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path
from typing import Dict, Iterator, List, Set, Tuple

import pytest

pytestmark = pytest.mark.closed_form

ROOT = Path(__file__).resolve().parents[1]
MAX_README_LINES = 250
FENCE = re.compile(r"^```.*?^```[ \t]*$", re.S | re.M)
CODE_SPAN = re.compile(r"(`+)(.+?)\1", re.S)
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def _pages() -> List[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _commands():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"<!-- (main|test)-command -->\s*```(?:bash|sh)?\n(.+?)\n```", text, re.S)
    return dict(blocks)


# =========================================================================== the two commands
def test_readme_gives_exactly_the_two_commands():
    cmds = _commands()
    assert set(cmds) == {"main", "test"}
    assert all("\n" not in c for c in cmds.values())   # each is one line to copy


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text()
    assert _commands()["test"] in ci.splitlines()


def test_main_command_uses_existing_entry_points():
    main = _commands()["main"]
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert "airsusp-fmu paper" in main.split("&&")[-1]
    assert 'airsusp-fmu = "airsusp_fmu.cli:main"' in pyproject
    from airsusp_fmu.cli import main as entry
    from airsusp_fmu.cli.main import build_parser
    assert callable(entry) and "paper" in _subcommands(build_parser())


def test_readme_fits_on_a_few_screens():
    lines = (ROOT / "README.md").read_text().count("\n")
    assert lines <= MAX_README_LINES, f"README.md has {lines} lines (at most {MAX_README_LINES}): move text to docs/"


# =========================================================================== links and anchors
def _prose(text: str) -> str:
    """``text`` without fenced code blocks and code spans (a link inside code is not a link)."""
    return CODE_SPAN.sub("", FENCE.sub("", text))


def slug(heading: str) -> str:
    """The anchor a code host (GitHub, GitLab) makes from a heading's text."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading.strip())      # a link in a heading: its text
    text = re.sub(r"[^\w\- ]", "", text.lower())
    return text.replace(" ", "-")


def anchors(text: str) -> Set[str]:
    """Every anchor of a Markdown page: its headings' slugs, repeats numbered."""
    seen: Dict[str, int] = {}
    found = set()
    for heading in re.findall(r"^#{1,6}[ \t]+(.+?)[ \t#]*$", FENCE.sub("", text), re.M):
        base = slug(heading)
        n = seen.get(base, 0)
        seen[base] = n + 1
        found.add(base if n == 0 else f"{base}-{n}")
    return found


def broken_links(page: Path, text: str) -> List[str]:
    """Each relative link of ``page`` whose file or anchor does not exist, with the reason."""
    problems = []
    for target in LINK.findall(_prose(text)):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):       # http:, https:, mailto: ...
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if path and not dest.exists():
            problems.append(f"{page.name}: {target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest.read_text() if path else text):
            problems.append(f"{page.name}: {target}: no heading #{anchor} in {dest.name}")
    return problems


def test_every_relative_link_and_anchor_resolves():
    problems = [p for page in _pages() for p in broken_links(page, page.read_text())]
    assert not problems, "\n".join(problems)
    assert sum(len(LINK.findall(_prose(p.read_text()))) for p in _pages()) >= 30   # the finder finds them


def test_the_link_checker_finds_a_broken_link_and_anchor(tmp_path):
    (tmp_path / "other.md").write_text("# Other page\n\n## The `check` command: any FMU\n\n## Twice\n\n## Twice\n")
    page = tmp_path / "page.md"
    text = ("See [a](other.md#the-check-command-any-fmu), [b](other.md#twice-1), [c](#here), "
            "[d](https://example.org/x).\n\n# Here\n\n"
            "Broken: [e](missing.md), [f](other.md#nowhere), ![g](no.png), [h](#twice).\n"
            "```\n[not a link](missing-too.md)\n```\n")
    problems = broken_links(page, text)
    assert [p.split(": ")[1] for p in problems] == ["missing.md", "other.md#nowhere", "no.png", "#twice"]


# =========================================================================== python -m and airsusp-fmu examples
def _code(text: str) -> Iterator[str]:
    """Every code block and code span of a page, as text."""
    for block in FENCE.findall(text):
        yield re.sub(r"\\\n\s*", " ", block)                # join continued shell lines
    for _, span in CODE_SPAN.findall(FENCE.sub("", text)):
        yield " ".join(span.split())                         # a span wrapped over lines is one command


def _python_modules() -> Set[str]:
    return {m for page in _pages() for code in _code(page.read_text())
            for m in re.findall(r"\bpython3? -m ([a-z_][\w.]*)", code)}   # MODULE: a placeholder


def test_every_python_m_module_exists_and_answers_help():
    modules = _python_modules()
    assert {"airsusp_fmu.demo", "airsusp_fmu.export.variables_doc", "pytest"} <= modules
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    assert not missing, f"python -m of modules that do not exist: {missing}"
    ours = sorted(m for m in modules if m.split(".")[0] == "airsusp_fmu")
    runs = {m: subprocess.Popen([sys.executable, "-m", m, "--help"], cwd=ROOT, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True) for m in ours}
    for m, proc in runs.items():
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 0 and "usage" in out.lower(), (m, proc.returncode, err[-500:])


def _subcommands(parser) -> Dict[str, object]:
    import argparse
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def cli_examples(text: str) -> List[Tuple[str, List[str]]]:
    """``(subcommand, options)`` of every ``airsusp-fmu SUBCOMMAND ...`` in the code of a page.

    A command ends at ``&&``, ``|``, ``;``, ``#`` or the end of its line. Only a lower-case word can be a
    subcommand: ``SUBCOMMAND`` is a placeholder, ``design:`` a message's prefix, ``command,`` prose.
    """
    found = []
    for code in _code(text):
        for line in code.splitlines():
            for cmd in re.findall(r"(?<![\w-])airsusp-fmu[ \t]+([^&|;#\n]+)", line):
                words = cmd.split()
                if not words or not re.fullmatch(r"[a-z][a-z0-9-]*", words[0]):
                    continue                                 # a placeholder, a message's prefix, prose
                options = [w.strip("[]").split("=")[0] for w in words[1:] if w.lstrip("[").startswith("--")]
                found.append((words[0], options))
    return found


def test_every_airsusp_fmu_example_is_in_the_parser():
    from airsusp_fmu.cli.main import build_parser
    subcommands = _subcommands(build_parser())
    problems, seen = [], set()
    for page in _pages():
        for sub, options in cli_examples(page.read_text()):
            seen.add(sub)
            if sub not in subcommands:
                problems.append(f"{page.name}: airsusp-fmu {sub}: no such subcommand")
                continue
            known = subcommands[sub]._option_string_actions
            problems += [f"{page.name}: airsusp-fmu {sub} {o}: no such option" for o in options if o not in known]
    assert not problems, "\n".join(problems)
    assert seen == set(subcommands), f"subcommands no page shows: {set(subcommands) - seen}"


def test_the_example_finder_reads_commands_and_skips_placeholders():
    text = ("```bash\nairsusp-fmu sweep X --n 3 \\\n    --jobs 2 && airsusp-fmu info X  # --not-this\n```\n"
            "Also `airsusp-fmu SUBCOMMAND --help`, `airsusp-fmu check FMU [--json [FILE]]`, the tool "
            "`airsusp-fmu-native`, and the message `airsusp-fmu design: bad requirement --h-star`.")
    assert cli_examples(text) == [("sweep", ["--n", "--jobs"]), ("info", []), ("check", ["--json"])]


# =========================================================================== dotted names
def _resolves(dotted: str) -> bool:
    """True when ``dotted`` is a module of the package or a name (attribute chain) in one."""
    import importlib
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for name in parts[i:]:
                obj = getattr(obj, name)
        except AttributeError:
            return False
        return True
    return False


def test_every_dotted_name_of_the_package_resolves():
    """``airsusp_fmu.host.settings.SETTINGS`` and the like, named anywhere in README or docs, exist."""
    names = {n.rstrip(".") for page in _pages() for n in re.findall(r"\bairsusp_fmu(?:\.\w+)+", page.read_text())}
    assert len(names) >= 20
    missing = sorted(n for n in names if not _resolves(n))
    assert not missing, f"names in the docs that the package does not have: {missing}"
    assert not _resolves("airsusp_fmu.host.no_such_module") and not _resolves("airsusp_fmu.paper.NO_SUCH_NAME")


#: the folders whose files the docs name by path (fmu_src/ is named by its folders only)
PATH_ROOTS = ("airsusp_fmu/", "tests/", "benchmarks/", "examples/", "docs/", ".ci/")


def test_every_file_the_docs_name_exists():
    """``tests/test_c_host.py``, ``benchmarks/sweep_bench.py``, ... as code spans in README and docs."""
    named = {span.split("::")[0].rstrip("/") for page in _pages() for _, span in CODE_SPAN.findall(page.read_text())
             if span.startswith(PATH_ROOTS) and not re.search(r"[ <*]", span)}
    assert len(named) >= 20
    missing = sorted(p for p in named if not (ROOT / p).exists())
    assert not missing, f"paths in the docs that do not exist: {missing}"


def test_the_tqdm_variables_the_docs_name_turn_the_bars_off():
    """docs/driver.md: the progress bars are tqdm's, and ``TQDM_DISABLE=1`` turns them off (tqdm reads its
    ``TQDM_*`` environment variables since 4.66.0, with their types fixed in 4.66.1, pyproject's floor)."""
    assert "`TQDM_DISABLE=1`" in (ROOT / "docs" / "driver.md").read_text()
    code = "import sys; from tqdm import tqdm; list(tqdm(range(3), file=sys.stderr, desc='bar'))"
    env = {k: v for k, v in os.environ.items() if not k.startswith("TQDM_")}
    shown, hidden = (subprocess.run([sys.executable, "-c", code], env=e, capture_output=True, text=True, timeout=60)
                     for e in (env, dict(env, TQDM_DISABLE="1")))
    assert shown.returncode == hidden.returncode == 0, shown.stderr + hidden.stderr
    assert "bar: 100%" in shown.stderr and "3/3" in shown.stderr
    assert hidden.stderr == ""
