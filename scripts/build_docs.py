"""The guide: docs/guide/*.md built into standalone HTML pages, and docs/guide/cli.md written
from the command line's own parser.

    python scripts/build_docs.py [OUT]      # cli.md written anew, the pages into OUT (build/docs)
    python scripts/build_docs.py --cli      # cli.md alone

Each page gets the shared stylesheet (style.css), an anchor on every heading (GitHub's slugs,
so a link that works on GitHub works in the pages), links between the guide's pages turned
from .md to .html, and its images copied into img/. The plugin ZIP carries the pages as its
help (scripts/build_plugin.py). Markdown by markdown-it-py (CommonMark, with tables).
"""

from __future__ import annotations

import argparse
import html
import re
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GUIDE = ROOT / "docs" / "guide"
CLI_MD = GUIDE / "cli.md"

STYLE = """\
body { margin: 0; font: 16px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #1f2328; }
nav { padding: 0.6em 2em; background: #f6f8fa; border-bottom: 1px solid #d0d7de; }
nav a { margin-right: 1.2em; }
main { max-width: 60em; padding: 1em 2em 3em; }
a { color: #0969da; }
h1, h2, h3 { line-height: 1.25; }
h1, h2 { border-bottom: 1px solid #d0d7de; padding-bottom: 0.3em; }
code { font: 0.9em ui-monospace, SFMono-Regular, Menlo, Consolas, monospace; background: #eff1f3;
  padding: 0.1em 0.3em; border-radius: 4px; }
pre { background: #f6f8fa; padding: 0.8em 1em; overflow-x: auto; border-radius: 6px; line-height: 1.35; }
pre code { background: none; padding: 0; font-size: 0.85em; }
table { border-collapse: collapse; margin: 1em 0; display: block; overflow-x: auto; }
th, td { border: 1px solid #d0d7de; padding: 0.3em 0.7em; vertical-align: top; }
th { background: #f6f8fa; }
img { max-width: 100%; }
"""

PAGE = """\
<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{title} — flightplan_gis</title>
<link rel="stylesheet" href="style.css">
</head>
<body>
<nav><a href="index.html">flightplan_gis guide</a>{nav}</nav>
<main>
{body}</main>
</body>
</html>
"""


# --- the command line's reference, from its parser ---------------------------------------------


def _cell(text: str) -> str:
    """Text for a Markdown table cell: one line, its pipes escaped."""
    return " ".join(text.split()).replace("|", "\\|")


def _invocation(formatter: argparse.HelpFormatter, action: argparse.Action) -> str:
    if not action.option_strings:
        return formatter._metavar_formatter(action, action.dest)(1)[0]
    if action.nargs == 0:
        return "`, `".join(action.option_strings)  # each flag in its own code span
    args = formatter._format_args(action, action.dest.upper())
    return "`, `".join(f"{o} {args}" for o in action.option_strings)


def _help(formatter: argparse.HelpFormatter, action: argparse.Action) -> str:
    text = formatter._expand_help(action) if action.help else ""
    default = action.default
    shown = default not in (None, False, [], argparse.SUPPRESS) and action.nargs != 0
    if shown and "default" not in text:
        value = f"{default:g}" if isinstance(default, float) else str(default)
        text = f"{text} (default {value})".strip()
    return text


def _command_section(name: str, summary: str, parser: argparse.ArgumentParser) -> list[str]:
    formatter = argparse.HelpFormatter(parser.prog, width=88)
    usage = formatter._format_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups, "usage: ")
    out = [f"## {name}", ""]
    if summary:
        out += [summary[0].upper() + summary[1:] + ".", ""]
    out += ["```", usage.strip(), "```", ""]
    for group in parser._action_groups:
        actions = [a for a in group._group_actions if not isinstance(a, argparse._HelpAction)]
        if not actions:
            continue
        out += [f"**{group.title}**", "", "| option | what it does |", "|---|---|"]
        for a in actions:
            out.append(f"| `{_cell(_invocation(formatter, a))}` | {_cell(_help(formatter, a))} |")
        out.append("")
    return out


def cli_markdown() -> str:
    """docs/guide/cli.md: every command's usage and options, as ``flightplan --help`` has them."""
    sys.path.insert(0, str(ROOT))
    from flightplan_gis.cli.app import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    summaries = {a.dest: a.help or "" for a in sub._choices_actions}
    top = argparse.HelpFormatter(parser.prog, width=88)
    out = [
        "# Command reference",
        "",
        "<!-- Written by scripts/build_docs.py from the command line's parser: run `make docs` after changing"
        " an option. -->",
        "",
        "Every command of `flightplan`, as its `--help` gives it (also `python -m flightplan_gis`). The",
        "guide's [commands page](commands.md) says what they are for and what the common settings do.",
        "",
        "```",
        top._format_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups, "usage: ").strip(),
        "```",
        "",
        "| option | what it does |",
        "|---|---|",
    ]
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction | argparse._HelpAction):
            continue
        out.append(f"| `{_cell(_invocation(top, a))}` | {_cell(_help(top, a))} |")
    out.append("")
    out.append("Commands: " + ", ".join(f"[{n}](#flightplan-{n})" for n in sub.choices) + ".")
    out.append("")
    for name, p in sub.choices.items():
        out += _command_section(f"flightplan {name}", summaries.get(name, ""), p)
    return "\n".join(out).rstrip("\n") + "\n"


# --- the pages ---------------------------------------------------------------------------------


def slug(text: str) -> str:
    """A heading's anchor as GitHub makes it: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", text.strip().lower()).replace(" ", "-")


def _markdown():
    from markdown_it import MarkdownIt

    return MarkdownIt("commonmark").enable(["table", "strikethrough"])


def _is_relative(url: str) -> bool:
    return bool(url) and not re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:|^/|^#", url)


def headings(text: str) -> list[tuple[int, str, str]]:
    """(level, text, anchor) of a Markdown page's headings, anchors unique as GitHub makes them."""
    md = _markdown()
    tokens = md.parse(text)
    seen: dict[str, int] = {}
    out = []
    for i, t in enumerate(tokens):
        if t.type == "heading_open":
            inline = tokens[i + 1]
            words = "".join(c.content for c in inline.children or [] if c.type in ("text", "code_inline"))
            base = slug(words)
            n = seen.get(base, 0)
            seen[base] = n + 1
            out.append((int(t.tag[1]), words, base if n == 0 else f"{base}-{n}"))
    return out


def render(path: Path, images: dict[str, Path]) -> tuple[str, str]:
    """(title, HTML body) of one page; its images noted in ``images`` (name in img/ -> source)."""
    md = _markdown()
    text = path.read_text(encoding="utf-8")
    tokens = md.parse(text)
    anchors = iter(headings(text))
    title = path.stem
    for i, t in enumerate(tokens):
        if t.type == "heading_open":
            level, words, anchor = next(anchors)
            t.attrSet("id", anchor)
            if level == 1 and title == path.stem:
                title = words
        for c in tokens[i].children or []:
            if c.type == "link_open":
                href = str(c.attrGet("href") or "")
                if _is_relative(href):
                    target, _, frag = href.partition("#")
                    if target.endswith(".md"):
                        target = target[: -len(".md")] + ".html"
                    c.attrSet("href", target + ("#" + frag if frag else ""))
            elif c.type == "image":
                src = str(c.attrGet("src") or "")
                if _is_relative(src):
                    source = (path.parent / src).resolve()
                    if not source.is_file():
                        raise SystemExit(f"{path.name}: no image {src}")
                    name = source.name
                    if images.setdefault(name, source) != source:
                        raise SystemExit(f"{path.name}: two images named {name}")
                    c.attrSet("src", f"img/{name}")
    return title, md.renderer.render(tokens, md.options, {})


def pages() -> list[Path]:
    """The guide's pages: the contents first, then in name order."""
    return sorted(GUIDE.glob("*.md"), key=lambda p: (p.name != "index.md", p.name))


def build(out: Path) -> Path:
    """Every page of docs/guide into ``out`` as HTML, with style.css and img/."""
    if out.exists():
        shutil.rmtree(out)
    (out / "img").mkdir(parents=True)
    (out / "style.css").write_text(STYLE, encoding="utf-8")
    images: dict[str, Path] = {}
    nav = "".join(
        f'<a href="{p}">{html.escape(t)}</a>'
        for p, t in (("example.html", "Example"), ("cli.html", "Commands"), ("plugin.html", "QGIS plugin"))
    )
    for md in pages():
        title, body = render(md, images)
        page = PAGE.format(title=html.escape(title), nav=nav, body=body)
        (out / md.with_suffix(".html").name).write_text(page, encoding="utf-8")
    for name, source in sorted(images.items()):
        shutil.copyfile(source, out / "img" / name)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Write docs/guide/cli.md and build the guide's pages.")
    ap.add_argument("out", nargs="?", default=str(ROOT / "build" / "docs"), help="folder of the pages")
    ap.add_argument("--cli", action="store_true", help="write docs/guide/cli.md only")
    args = ap.parse_args(argv)
    CLI_MD.write_text(cli_markdown(), encoding="utf-8")
    print(f"wrote {CLI_MD.relative_to(ROOT)}")
    if not args.cli:
        print(f"wrote {build(Path(args.out))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
