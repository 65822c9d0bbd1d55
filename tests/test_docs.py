"""The README and docs/*.md: every relative link points at a file (and a heading) that exists,
and the README stays short enough to be read first (issue 22: users first, internals in docs/)."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^```.*?^```", re.M | re.S)


def slug(heading):
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower().replace("`", ""))
    return text.replace(" ", "-")


def anchors(page):
    return {slug(line.lstrip("#")) for line in FENCE.sub("", page.read_text()).splitlines()
            if line.startswith("#")}


def links(page):
    """(target, anchor) of every relative link outside code blocks."""
    for target in LINK.findall(FENCE.sub("", page.read_text())):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        yield path, anchor


def test_every_relative_link_resolves():
    broken = []
    for page in PAGES:
        for path, anchor in links(page):
            dest = (page.parent / path).resolve() if path else page
            if not dest.exists():
                broken.append(f"{page.relative_to(ROOT)}: {path} does not exist")
            elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                broken.append(f"{page.relative_to(ROOT)}: no heading #{anchor} in {dest.relative_to(ROOT)}")
    assert not broken, "\n".join(broken)


def test_readme_is_short_and_users_first():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) < 300
    order = ["## Set up and run the example", "## Run the tests", "## Run your own FMUs",
             "## Write your own component", "## Use dobsim's FMUs elsewhere", "## Gate FMUs in your CI",
             "## Reproduce a paper", "## Command line", "## More"]
    assert [text.index(h) for h in order] == sorted(text.index(h) for h in order)


def test_slug_is_githubs():
    assert slug(" What dobsim hosts, feature by feature") == "what-dobsim-hosts-feature-by-feature"
    assert slug(" Paper studies (`dobsim reproduce`)") == "paper-studies-dobsim-reproduce"
