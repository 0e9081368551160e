"""README.md and the user guide in docs/: every relative link resolves, the quick start parses, no process words."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def _links(page: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)  # not inside code blocks
    return [m.group(1) for m in LINK.finditer(text)]


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_relative_link_resolves(page):
    for target in _links(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
            continue  # a web address or an anchor in the same page
        path = (page.parent / target.split("#", 1)[0]).resolve()
        assert path.exists(), f"{page.name}: link to a missing file: {target}"


def test_the_link_check_sees_links():
    assert "docs/commands.md" in _links(ROOT / "README.md")


GUIDE = ["commands", "scenarios", "closed_loop", "exports", "sweeps", "paper_reproduction", "development",
         "performance", "modules", "architecture", "file_safety"]


def test_readme_links_the_user_guide():
    links = {Path(t.split("#", 1)[0]).name for t in _links(ROOT / "README.md")}
    for name in GUIDE:
        assert f"{name}.md" in links, name


PROCESS_WORDS = re.compile(r"\b(issues?|round|rounds|helpers?|PAPER_NOTES|DRAKE_NOTES|STYLE\.md)\b", re.I)


@pytest.mark.parametrize("page", ["README.md", "benchmarks/README.md",
                                  *sorted(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md"))])
def test_no_process_words(page):
    hits = PROCESS_WORDS.findall((ROOT / page).read_text(encoding="utf-8"))
    assert not hits, f"{page}: {hits}"


def test_the_reports_texts_speak_of_the_product():
    """The report's notes are string literals of antenna_drake/paper/: none speaks of issues or rounds."""
    import ast

    words = re.compile(r"\b(the issue|issue \d+|first round|this round|last round)\b", re.I)
    hits = []
    for path in sorted((ROOT / "antenna_drake" / "paper").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and words.search(node.value):
                hits.append(f"{path.name}:{node.lineno}: {words.search(node.value)[0]}")
    assert not hits, hits


def test_readme_quick_start_commands_parse_and_the_template_loads(tmp_path):
    from antenna_drake.cli import make_parser
    from antenna_drake.config.scenario import load_scenario

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"## Your own mount.*?```bash\n(.*?)```", text, re.S).group(1)
    commands = [shlex.split(line.split("#", 1)[0]) for line in block.splitlines() if line.startswith("antenna-drake")]
    assert [c[1] for c in commands] == ["info", "modal", "size", "simulate", "loop"]
    parser = make_parser()
    for c in commands:
        args = parser.parse_args(c[1:])
        assert args.scenario == "my_mount.yaml"
    assert "cp docs/my_mount.yaml my_mount.yaml" in block
    s = load_scenario(ROOT / "docs" / "my_mount.yaml")
    base = load_scenario("paper_calibrated")
    assert s.name == "my_mount" and s.payload.mass_kg > 0
    assert s.legs.stiffness_n_per_m != base.legs.stiffness_n_per_m and s.layout == base.layout
