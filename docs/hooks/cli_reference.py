"""mkdocs hook: the command-line reference is generated from the CLI's own parsers.

A page containing the line ``<!-- cli-reference -->`` gets, in its place, the
``--help`` text of ``slowfast`` and of every subcommand, so the reference can never
disagree with the code.
"""

MARKER = "<!-- cli-reference -->"


def _help_blocks() -> str:
    from slowfast.cli import build_parser

    parser = build_parser()
    out = ["## slowfast", "", "```text", parser.format_help().rstrip(), "```", ""]
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, p in sub.choices.items():
        out += [f"## slowfast {name}", "", "```text", p.format_help().rstrip(), "```", ""]
    return "\n".join(out)


def on_page_markdown(markdown, page, config, files):  # noqa: ARG001 - mkdocs hook signature
    if MARKER in markdown:
        return markdown.replace(MARKER, _help_blocks())
    return markdown
