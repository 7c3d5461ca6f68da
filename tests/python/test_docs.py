"""The documentation: a short README whose links and FMPy example work, docs/ pages that link
to files and headings that exist."""

import contextlib
import io
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```.*?^```", re.M | re.S)
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def _prose(text):
    """The text outside fenced code blocks, where a bracket is no link."""
    return FENCE.sub("", text)


def _anchor(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(page):
    return {_anchor(m) for m in re.findall(r"^#+ (.+)$", _prose(page.read_text()), re.M)}


def test_the_readme_is_a_front_door_of_at_most_8_kb():
    assert (ROOT / "README.md").stat().st_size <= 8192


#: What a clone of the repository does not have: the files the project was specified in.
OUTSIDE = re.compile(r"\.\./shared\b|\bshared/(?:paper|DESIGN)\.md|\bDESIGN(?:\.md)?\b|\bpaper\.md\b")


def test_no_file_cites_a_path_outside_the_repository():
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True,
                           timeout=60).stdout.decode().split("\0")
    cited = []
    for name in filter(None, files):
        path = ROOT / name
        if name == "tests/python/test_docs.py" or not path.is_file():
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue  # a binary file
        cited += [f"{name}:{text.count(chr(10), 0, m.start()) + 1}: {m.group()}" for m in OUTSIDE.finditer(text)]
    assert not cited, "cite the paper by title and the readings by fmus/fd/src/fmu_doc.md: " + "; ".join(cited)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_points_to_an_existing_file_and_heading(page):
    broken = []
    for target in LINK.findall(_prose(page.read_text())):
        if re.match(r"[a-z]+:", target):
            continue  # an absolute URL: not this repository's to check
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.is_relative_to(ROOT):
            broken.append(f"{target}: outside the repository")
        elif not file.exists():
            broken.append(f"{target}: no file {file}")
        elif anchor and file.suffix == ".md" and anchor not in _anchors(file):
            broken.append(f"{target}: no heading #{anchor} in {file.name}")
    assert not broken, f"{page.name}: " + "; ".join(broken)


def test_every_docs_page_is_linked_from_the_readme():
    readme = _prose((ROOT / "README.md").read_text())
    linked = {(ROOT / t.partition("#")[0]).resolve() for t in LINK.findall(readme)}
    assert not [p.name for p in PAGES[1:] if p.resolve() not in linked]


def test_the_readme_fmpy_example_diagnoses_the_actuator_fault(dist):
    readme = (ROOT / "README.md").read_text()
    example = re.search(r"## Use it from FMPy.*?```python\n(.*?)```", readme, re.S).group(1)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(example.replace('"dist/', f'"{dist}/'), {})
    fault, t_fault, dtau_hat = re.fullmatch(
        r"fault (\S+) detected at (\S+) s, estimated actuator fault (\S+) N.m\n", out.getvalue()
    ).groups()
    assert int(fault) == 1
    assert 4.0 < float(t_fault) < 4.3
    assert abs(float(dtau_hat) + 50.0) < 5.0  # the 10 % identification tolerance
