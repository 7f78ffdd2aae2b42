"""The guide stays whole: docs/guide/cli.md is what the parser gives now, every page is in the
contents, every relative link between the README and the guide's pages reaches a file and
its anchor, and the pages build into HTML with their images and links (scripts/build_docs.py)."""

from __future__ import annotations

import re
import sys

import pytest

from tests.conftest import ROOT
from tests.helpers import PageLinks

GUIDE = ROOT / "docs" / "guide"
sys.path.insert(0, str(ROOT / "scripts"))

import build_docs  # noqa: E402  (scripts/ is no package)

#: The sections of plugin.md that the algorithms' Help opens (help/plugin.html#...).
PLUGIN_HEADINGS = (
    "Plan survey",
    "Plan corridor",
    "Survey options table",
    "Direct georeferencing budget",
    "Check flight photos",
    "Survey report",
    "Install dependencies",
)
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")


def test_the_command_reference_is_the_parsers():
    assert (GUIDE / "cli.md").read_text(encoding="utf-8") == build_docs.cli_markdown(), (
        "docs/guide/cli.md is not what the parser gives: run `make docs`"
    )


def test_the_command_reference_has_every_command_and_option():
    from flightplan_gis.cli.app import build_parser

    text = (GUIDE / "cli.md").read_text(encoding="utf-8")
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, parser in sub.choices.items():
        assert f"## flightplan {name}\n" in text
        for action in parser._actions:
            for flag in action.option_strings:
                assert flag == "-h" or flag == "--help" or f"`{flag}" in text, (name, flag)


def test_the_plugin_page_has_a_section_for_each_algorithm():
    text = (GUIDE / "plugin.md").read_text(encoding="utf-8")
    for heading in PLUGIN_HEADINGS:
        assert f"\n### {heading}\n" in text, heading
    anchors = {a for _, _, a in build_docs.headings(text)}
    assert {build_docs.slug(h) for h in PLUGIN_HEADINGS} <= anchors


def test_every_page_is_in_the_contents_and_the_readme():
    contents = (GUIDE / "index.md").read_text(encoding="utf-8")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for page in GUIDE.glob("*.md"):
        if page.name != "index.md":
            assert f"]({page.name})" in contents, page.name
        assert f"](docs/guide/{page.name})" in readme, page.name


def _code_free(text: str) -> str:
    """The page without its fenced blocks and code spans, where links are not links."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)
    return re.sub(r"`[^`]*`", "", text)


@pytest.mark.parametrize("page", [ROOT / "README.md", *sorted(GUIDE.glob("*.md"))], ids=lambda p: p.name)
def test_every_relative_link_reaches_its_file_and_anchor(page):
    for url in LINK.findall(_code_free(page.read_text(encoding="utf-8"))):
        if re.match(r"^[a-z]+:", url):
            continue
        target, _, anchor = url.partition("#")
        path = (page.parent / target).resolve() if target else page
        assert path.is_file(), f"{page.name}: {url}"
        if page.parent == GUIDE:  # the guide's pages link only among themselves and to docs/
            assert path.is_relative_to(ROOT / "docs"), f"{page.name}: {url}"
        if anchor:
            assert path.suffix == ".md", f"{page.name}: {url}"
            anchors = {a for _, _, a in build_docs.headings(path.read_text(encoding="utf-8"))}
            assert anchor in anchors, f"{page.name}: {url}"


def test_slugs_are_githubs():
    assert build_docs.slug("DJI Fly: the Mini 4 Pro, Mini 5 Pro, Air 3 and Air 3S") == (
        "dji-fly-the-mini-4-pro-mini-5-pro-air-3-and-air-3s"
    )
    assert build_docs.slug("After the flight: the photo check") == "after-the-flight-the-photo-check"
    assert build_docs.slug("flightplan plan") == "flightplan-plan"
    assert [a for _, _, a in build_docs.headings("# A\n\n## A\n\n## A\n")] == ["a", "a-1", "a-2"]


def test_the_pages_build_with_their_links_images_tables_and_code(tmp_path):
    out = build_docs.build(tmp_path / "docs")
    built = {p.name: p for p in out.glob("*.html")}
    assert set(built) == {p.with_suffix(".html").name for p in GUIDE.glob("*.md")}
    assert (out / "style.css").is_file()
    pages = {name: PageLinks(path.read_text(encoding="utf-8")) for name, path in built.items()}
    for name, page in pages.items():
        for ref in page.refs:
            if re.match(r"^[a-z]+:", ref):
                continue
            target, _, anchor = ref.partition("#")
            assert not target.endswith(".md"), f"{name}: {ref}"
            path = (out / target).resolve() if target else built[name]
            assert path.is_file() and path.is_relative_to(out.resolve()), f"{name}: {ref}"
            if anchor:
                assert anchor in pages[path.name].ids, f"{name}: {ref}"
    assert {"table", "pre", "code"} <= pages["outputs.html"].tags | pages["example.html"].tags
    assert "table" in pages["outputs.html"].tags and "pre" in pages["example.html"].tags
    assert "img" in pages["plugin.html"].tags and (out / "img" / "plugin_result.png").is_file()
    assert {build_docs.slug(h) for h in PLUGIN_HEADINGS} <= pages["plugin.html"].ids
