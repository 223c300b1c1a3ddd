"""MkDocs hook: the tutorial notebook's links to other pages, as the site spells them.

mkdocs-jupyter renders a notebook's markdown cells without MkDocs's link resolution, so a
link written for Jupyter and GitHub, `[commands](commands.md)`, stays `commands.md` in the
page and points at nothing on the site. After each notebook page is rendered, every
relative `href` that names a page of the site (`NAME.md`, `NAME.md#anchor`) becomes that
page's URL relative to the notebook's; one that names no page fails the build.
"""

from __future__ import annotations

import posixpath
import re

_HREF = re.compile(r'href="(?![a-z]+:|#|/)([^"#]+\.md)(#[^"]*)?"')
#: The site's markdown pages, source path -> File (set when the build collects its files).
_PAGES: dict = {}


def on_post_page(output, page, config):
    if not page.file.src_uri.endswith(".ipynb"):
        return output
    here = posixpath.dirname(page.file.src_uri)

    def replace(m):
        target = posixpath.normpath(posixpath.join(here, m.group(1)))
        if target not in _PAGES:
            raise ValueError(f"{page.file.src_uri} links to {m.group(1)!r}, which is no page of the site")
        url = posixpath.relpath("/" + _PAGES[target].url, "/" + page.url)
        return f'href="{url}/{m.group(2) or ""}"'

    return _HREF.sub(replace, output)


def on_files(files, config):
    _PAGES.clear()
    _PAGES.update({f.src_uri: f for f in files if f.src_uri.endswith(".md")})
    return files
