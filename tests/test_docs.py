"""The README stays the short entry and the docs hold no commit hashes; every relative link resolves."""

from __future__ import annotations

import importlib.util
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
DOCS = REPO / "docs"
README_MAX_LINES = 300

HEX_WORD = re.compile(r"(?<![0-9A-Za-z_])[0-9a-f]{7,40}(?![0-9A-Za-z_])")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def user_facing_pages() -> list[Path]:
    """README.md, every Markdown page of docs/ and the FMU readmes the docs include (the build output and the
    generated API pages left out)."""
    pages = [p for p in DOCS.rglob("*.md") if not {"_build", "generated"} & set(p.relative_to(DOCS).parts)]
    return [README, *sorted(pages), REPO / "fmus" / "README.md", *sorted(REPO.glob("fmus/*/readme.md"))]


def commits_among(words: set[str]) -> set[str]:
    """The words that name a commit of this repository (``git cat-file --batch-check`` on ``word^{commit}``)."""
    if subprocess.run(["git", "-C", str(REPO), "rev-parse", "--git-dir"], capture_output=True).returncode != 0:
        pytest.skip(f"{REPO} is not a git repository: no commits to look words up in")
    ordered = sorted(words)
    done = subprocess.run(["git", "-C", str(REPO), "cat-file", "--batch-check"], check=True, capture_output=True,
                          text=True, input="".join(f"{w}^{{commit}}\n" for w in ordered))
    answers = done.stdout.splitlines()
    assert len(answers) == len(ordered), done.stdout
    return {word for word, answer in zip(ordered, answers) if not answer.endswith((" missing", " ambiguous"))}


def relative_links(page: Path) -> list[str]:
    """The link and image targets of a Markdown page that are neither URLs nor in-page anchors."""
    targets = LINK.findall(page.read_text(encoding="utf-8"))
    return [t for t in targets if not re.match(r"[a-z][a-z0-9+.-]*:", t) and not t.startswith("#")]


def test_readme_is_under_300_lines():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) < README_MAX_LINES, f"README.md has {len(lines)} lines; the reference belongs in docs/"


@pytest.mark.parametrize("page", user_facing_pages(), ids=lambda p: p.relative_to(REPO).as_posix())
def test_page_names_no_commit(page):
    """No commit hash as a baseline in user-facing text: no 7-40 hex-digit word that git resolves to a commit."""
    text = page.read_text(encoding="utf-8")
    assert "f8dd445" not in text
    commits = commits_among(set(HEX_WORD.findall(text)))
    assert not commits, f"{page.relative_to(REPO)} names commits {sorted(commits)}"


def test_commit_lookup_finds_a_commit_of_this_repository():
    """The look-up the page test relies on does find a commit (here HEAD, abbreviated to 7 digits)."""
    head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short=7", "HEAD"], capture_output=True, text=True)
    if head.returncode != 0:
        pytest.skip(f"{REPO} is not a git repository")
    word = head.stdout.strip()
    assert HEX_WORD.findall(f"measured against {word}, same run") == [word]
    assert commits_among({word, "0123abc"}) >= {word}


@pytest.mark.parametrize("page", user_facing_pages(), ids=lambda p: p.relative_to(REPO).as_posix())
def test_every_relative_link_points_to_a_file(page):
    links = relative_links(page)
    missing = [t for t in links if not (page.parent / t.split("#", 1)[0]).exists()]
    assert not missing, f"{page.relative_to(REPO)} links to missing files: {missing}"


def test_readme_links_into_the_docs():
    """The README is the entry: it links to every page of docs/ it promises, and they exist."""
    linked = {t for t in relative_links(README) if t.startswith("docs/")}
    assert {"docs/index.md", "docs/commands.md", "docs/fmus.md", "docs/architecture.md", "docs/design.md",
            "docs/performance.md", "docs/api/index.md"} <= linked


def test_docs_index_lists_every_page_by_glob():
    """Pages added to docs/ later appear in the table of contents without an edit of the index, and the glob
    matches a page today (Sphinx warns of a glob that matches nothing, and the build treats warnings as errors)."""
    index = (DOCS / "index.md").read_text(encoding="utf-8")
    toctree = re.search(r"```\{toctree\}\n(.*?)```", index, re.S).group(1)
    options = [line for line in toctree.splitlines() if line.startswith(":")]
    entries = [line.strip() for line in toctree.splitlines() if line.strip() and not line.startswith(":")]
    assert ":glob:" in options and "*" in entries
    named = [name for name in entries if name != "*"]
    for name in named:
        assert (DOCS / f"{name}.md").is_file(), name
    globbed = {p.stem for p in DOCS.glob("*.md")} - {"index", *named}
    assert globbed, "the glob matches no page"


def plain_docstrings():
    """The docs build's extension that reads the docstrings' plain-text notation as text."""
    spec = importlib.util.spec_from_file_location("plain_docstrings", DOCS / "_ext" / "plain_docstrings.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_docstring_bars_are_escaped_outside_literals_tables_and_doctests():
    lines = ["Maximum absolute tracking error max |r - y|.", "", "``|x|`` stays literal, `|y|` too.", "",
             "+---+---+", "| a | b |", "+---+---+", "", ">>> abs(-1) | 0", "1"]
    assert plain_docstrings().plain_text(lines) == [
        r"Maximum absolute tracking error max \|r - y\|.", "", "``|x|`` stays literal, `|y|` too.", "",
        "+---+---+", "| a | b |", "+---+---+", "", ">>> abs(-1) | 0", "1"]


def test_docstring_equation_block_after_a_colon_becomes_a_literal_block_shown_as_written():
    lines = ["At each sample:", "", "    u = |e|", "          sat(u)", "", "Then |v|.", "", "Parameters:", "x"]
    assert plain_docstrings().plain_text(lines) == [
        "At each sample::", "", "    u = |e|", "          sat(u)", "", r"Then \|v\|.", "", "Parameters:", "x"]
