"""The built site, as a reader's browser shows it: headless Chromium at 1280 px.

The site is built once (`mkdocs build --strict`, no network) and each page is opened from
disk in Chromium, driven over the DevTools protocol (a websocket; `websockets` is a
dependency of the docs tooling already in the venv). On every page:

- math: every `arithmatex` element was typeset by the vendored KaTeX (no raw `\\(`, no
  `katex-error`), and the model page has its equations;
- lists: no paragraph holds a line that starts like a list item (`- `, `1. `), which is
  what a list with no blank line before it renders as;
- width: nothing is wider than the page at 1280 px unless it sits in a box that scrolls
  (a table, code, display math), and the page itself does not scroll sideways; on the
  commands page no `--help` block needs to scroll at all.

And the built site's links: every relative `href`/`src` names a file of the site (and an
`id` on it, for `#anchor`), and no page loads a script, style sheet or font from the
network (the site works offline). Links to other sites are not followed (no network here).

Chromium comes from Debian (`make browser`: `apt-get install -y chromium`). Without it the
test fails in one line saying so, unless PD_MUJOCO_NO_BROWSER=1 (then it skips, saying why).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest

ROOT = Path(__file__).resolve().parent.parent
WIDTH, HEIGHT = 1280, 900

#: Run in each page once it has loaded: waits for KaTeX, then measures. Returns JSON.
_CHECK = r"""
(async () => {
  const wait = ms => new Promise(r => setTimeout(r, ms));
  const maths = () => [...document.querySelectorAll('.arithmatex')];
  for (let i = 0; i < 100 && maths().some(m => !m.querySelector('.katex')); i++) await wait(50);
  const article = document.querySelector('article') || document.body;
  const box = (document.querySelector('.md-content') || article).getBoundingClientRect();
  const scrolls = el => ['auto', 'scroll'].includes(getComputedStyle(el).overflowX);
  const wide = [];
  for (const el of article.querySelectorAll('*')) {
    const r = el.getBoundingClientRect();
    if (r.width === 0 || r.right <= box.right + 1) continue;
    let up = el.parentElement, held = false;
    while (up && up !== article.parentElement) {
      if (scrolls(up) && up.getBoundingClientRect().right <= box.right + 1) { held = true; break; }
      up = up.parentElement;
    }
    if (!held && !scrolls(el)) wide.push(el.tagName + '.' + el.className + ': ' + (el.textContent || '').slice(0, 60));
  }
  const itemInParagraph = [...article.querySelectorAll('p')]
    .filter(p => /\n\s*(?:[-*+]|\d+\.) \S/.test(p.textContent))
    .map(p => p.textContent.slice(0, 80));
  return JSON.stringify({
    math: maths().length,
    typeset: maths().filter(m => m.querySelector('.katex') && !m.querySelector('.katex-error')).length,
    errors: [...document.querySelectorAll('.katex-error')].map(e => e.textContent.slice(0, 60)),
    raw: maths().filter(m => !m.querySelector('.katex')).map(m => m.textContent.slice(0, 60)),
    itemInParagraph,
    wide: wide.slice(0, 5),
    pageWidth: document.documentElement.scrollWidth,
    viewWidth: window.innerWidth,
    codeScrolls: [...article.querySelectorAll('pre > code')]
      .filter(c => c.scrollWidth > c.clientWidth + 1).map(c => c.textContent.slice(0, 60)),
  });
})()
"""


def _chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if path := shutil.which(name):
            return path
    if os.environ.get("PD_MUJOCO_NO_BROWSER") == "1":
        pytest.skip("PD_MUJOCO_NO_BROWSER=1: the site is not checked in a browser")
    pytest.fail(
        "chromium not found: `make browser` installs it (apt-get install -y chromium), "
        "or set PD_MUJOCO_NO_BROWSER=1 to skip the browser checks",
        pytrace=False,
    )


def _build(out: Path) -> Path:
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "MUJOCO_GL": "egl", "NO_MKDOCS_2_WARNING": "1"},
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return out


def _pages(site: Path) -> list[Path]:
    return sorted(p for p in site.rglob("index.html") if not p.parent.name.startswith(("assets", "search")))


class _Browser:
    """One headless Chromium and one tab, over the DevTools protocol."""

    def __init__(self, profile: Path):
        from websockets.sync.client import connect

        self.process = subprocess.Popen(
            [
                _chromium(),
                "--headless=new",
                "--no-sandbox",
                "--disable-gpu",
                "--no-first-run",
                f"--user-data-dir={profile}",
                f"--window-size={WIDTH},{HEIGHT}",
                "--remote-debugging-port=0",
                "about:blank",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        port_file = profile / "DevToolsActivePort"
        for _ in range(300):
            if port_file.exists() and len(port_file.read_text().split()) == 2:
                break
            time.sleep(0.1)
        else:
            self.process.kill()
            raise RuntimeError("chromium started but opened no DevTools port in 30 s")
        port, path = port_file.read_text().split()
        self.ws = connect(f"ws://127.0.0.1:{port}{path}", max_size=None, open_timeout=30)
        self.next_id = 0
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self.session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        self.call("Page.enable", session=True)
        self.call(
            "Emulation.setDeviceMetricsOverride",
            session=True,
            width=WIDTH,
            height=HEIGHT,
            deviceScaleFactor=1,
            mobile=False,
        )

    def call(self, method: str, session: bool = False, **params):
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = self.session
        self.ws.send(json.dumps(message))
        while True:
            reply = json.loads(self.ws.recv(timeout=60))
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def check(self, page: Path) -> dict:
        self.call("Page.navigate", session=True, url=page.as_uri())
        for _ in range(200):  # until the page and its scripts have loaded
            state = self.call("Runtime.evaluate", session=True, expression="document.readyState")
            if state["result"].get("value") == "complete":
                break
            time.sleep(0.05)
        result = self.call("Runtime.evaluate", session=True, expression=_CHECK, awaitPromise=True)
        return json.loads(result["result"]["value"])

    def close(self):
        self.ws.close()
        self.process.terminate()
        self.process.wait(timeout=30)


@pytest.mark.slow
def test_the_built_site_reads_well_in_a_browser_and_every_link_resolves(tmp_path):
    """One build (minutes), both checks: the pages in Chromium, then the links."""
    _chromium()  # fails (or skips) before the build when there is no browser
    site = _build(tmp_path / "site")
    _check_pages(site, tmp_path / "profile")
    _check_links(site)


def _check_pages(site: Path, profile: Path) -> None:
    browser = _Browser(profile)
    problems, math = [], {}
    try:
        for page in _pages(site):
            name = str(page.parent.relative_to(site)) or "index"
            got = browser.check(page)
            math[name] = got["typeset"]
            if got["raw"] or got["errors"] or got["typeset"] != got["math"]:
                problems.append(f"{name}: math not typeset: {got['raw'][:3] + got['errors'][:3]}")
            if got["itemInParagraph"]:
                problems.append(f"{name}: a list item inside a paragraph: {got['itemInParagraph'][:3]}")
            if got["wide"] or got["pageWidth"] > got["viewWidth"]:
                problems.append(f"{name}: wider than {WIDTH} px ({got['pageWidth']} px): {got['wide'][:3]}")
            if name == "commands" and got["codeScrolls"]:
                problems.append(f"commands: --help wider than its block: {got['codeScrolls'][:3]}")
    finally:
        browser.close()
    assert not problems, "\n".join(problems)
    assert math["model"] >= 10, math  # the model page's equations are math, not code


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links: list[tuple[str, str, str]] = []  # (tag, attribute, value)
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        for key, value in attrs:
            if key == "id" and value:
                self.ids.add(value)
            if key in ("href", "src") and value:
                self.links.append((tag, key, value))


def _parse(path: Path) -> _Links:
    parser = _Links()
    parser.feed(path.read_text(errors="replace"))
    return parser


def _check_links(site: Path) -> None:
    parsed = {p: _parse(p) for p in site.rglob("*.html")}
    broken, remote = [], []
    for page, links in parsed.items():
        for tag, attribute, value in links.links:
            url = urlsplit(value)
            if url.scheme in ("http", "https") or value.startswith("//"):
                if tag in ("script", "img", "iframe", "link", "source", "video", "audio"):
                    remote.append(f"{page.relative_to(site)}: <{tag} {attribute}={value}>")
                continue
            if url.scheme in ("mailto", "data", "javascript") or not (url.path or url.fragment):
                continue
            if url.path.startswith("/"):  # the 404 page links from the site's root
                target = site / unquote(url.path).lstrip("/")
            else:
                target = (page.parent / unquote(url.path)).resolve() if url.path else page
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                broken.append(f"{page.relative_to(site)}: {value}")
            elif url.fragment and target.suffix == ".html":
                ids = parsed[target].ids if target in parsed else _parse(target).ids
                if url.fragment not in ids:
                    broken.append(f"{page.relative_to(site)}: {value} (no such anchor)")
    assert not broken, "broken links:\n" + "\n".join(broken[:30])
    assert not remote, "loaded from the network:\n" + "\n".join(remote[:30])


def test_no_browser_fails_in_one_line_or_skips_when_told(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))  # no chromium on it
    monkeypatch.delenv("PD_MUJOCO_NO_BROWSER", raising=False)
    with pytest.raises(pytest.fail.Exception) as failed:
        _chromium()
    assert "\n" not in str(failed.value) and "make browser" in str(failed.value)
    assert "PD_MUJOCO_NO_BROWSER=1" in str(failed.value)
    monkeypatch.setenv("PD_MUJOCO_NO_BROWSER", "1")
    with pytest.raises(pytest.skip.Exception, match="not checked in a browser"):
        _chromium()
