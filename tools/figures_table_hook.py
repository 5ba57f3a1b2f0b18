"""mkdocs hook: the table of figures on ``figures.md`` is the figure registry's, drawn at build.

The page holds the two markers; between them the built site shows
:func:`microrobot_experiments.figures.registry.docs_table`, so a new figure is its module and its
registry entry, and the table cannot go stale.
"""

from __future__ import annotations

import re

START = "<!-- registry: the figure registry's table, filled in when the site is built -->"
END = "<!-- /registry -->"
_BLOCK = re.compile(re.escape(START) + r"\n(.*?)" + re.escape(END), re.S)


def fill(markdown: str) -> str:
    """The page with the registry's table between the markers (ValueError if they are lost)."""
    from microrobot_experiments.figures.registry import docs_table

    if not _BLOCK.search(markdown):
        raise ValueError(f"figures.md lost its registry markers: {START} ... {END}")
    return _BLOCK.sub(lambda _: f"{START}\n{docs_table()}{END}", markdown, count=1)


def on_page_markdown(markdown: str, page, config, files) -> str:  # noqa: ANN001 - mkdocs' hook
    if page.file.src_path == "figures.md":
        return fill(markdown)
    return markdown
