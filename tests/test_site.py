"""The results site (``stratbench site``): what it writes, and the site in a real headless
browser (Debian's chromium driven by Selenium with the system chromedriver).

The browser test loads every page from ``file://`` and checks: no console error, no missing
resource (every image decoded, ``naturalWidth > 0``; every stylesheet, script and link target a
file that exists), every in-page anchor an element, sorting a column reorders the rows (in the
order the values require, both ways), and a filter narrows them to exactly the rows of the CSV
that match. A site with one image removed must fail the same checks (the checks can fail).

``STRATBENCH_SCREENSHOTS=DIR`` builds the site of every committed results folder instead and
saves screenshots of its index and one experiment page into DIR (``docs/images/``).
"""

from __future__ import annotations

import csv
import os
import shutil
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from stratbench.core.errors import UsageError
from stratbench.site import build_site
from stratbench.site.builder import MARKER

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
#: committed folders the browser test builds its site from: an experiment, an experiment
#: with quality pictures and spectra, the bench (no cells.csv) and the self-check (a report only)
SITE_FOLDERS = ["mitchell", "quality", "bench", "selfcheck"]
SCREENSHOTS_ENV = "STRATBENCH_SCREENSHOTS"


def _write_folder(folder: Path, description: str, layout: str) -> None:
    folder.mkdir(parents=True)
    (folder / "manifest.json").write_text(
        '{"experiment": "tricky", "status": "complete", "finished": "2026-01-01T00:00:00+00:00",'
        f' "git": {{"commit": "abc123"}}, "config": {{"description": {description!r}}}}}'
        .replace("'", '"'), encoding="utf-8")
    with (folder / "cells.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["integrand_label", "layout_label", "dim", "n", "variance"])
        writer.writerow(["ball", layout, "2", "16", "0.5"])
        writer.writerow(["ball", "jittered", "2", "64", "0.125"])
    with (folder / "fits.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["integrand_label", "layout_label", "dim", "slope", "verdict"])
        writer.writerow(["ball", layout, "2", "-1.0", "consistent"])


def test_every_text_is_escaped(tmp_path):
    """A description and a label holding markup are shown as text, never as markup."""
    _write_folder(tmp_path / "in" / "tricky", "<script>alert(1)</script> & more",
                  '<img src=x onerror="alert(2)">')
    (tmp_path / "in" / "tricky" / "plots").mkdir()
    (tmp_path / "in" / "tricky" / "plots" / 'variance_a b#"1.png').write_bytes(b"png")
    pages = build_site([tmp_path / "in"], tmp_path / "site")
    assert (tmp_path / "site" / "tricky" / "plots" / 'variance_a b#"1.png').is_file()
    assert 'src="plots/variance_a%20b%23%221.png"' in pages[1].read_text(encoding="utf-8")
    for page in pages:
        html = page.read_text(encoding="utf-8")
        assert "<script>alert" not in html and "<img src=x" not in html, page
    experiment = pages[1].read_text(encoding="utf-8")
    assert "&lt;script&gt;alert(1)&lt;/script&gt; &amp; more" in experiment
    assert "&lt;img src=x onerror=&quot;alert(2)&quot;&gt;" in experiment
    assert "1 consistent" in pages[0].read_text(encoding="utf-8")


def test_refuses_what_is_no_results_and_a_foreign_out_folder(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(UsageError, match="holds no results"):
        build_site([tmp_path / "empty"], tmp_path / "site")
    _write_folder(tmp_path / "in" / "tricky", "d", "independent")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me")
    with pytest.raises(UsageError, match="holds no stratbench site"):
        build_site([tmp_path / "in"], tmp_path / "mine")
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep me"
    build_site([tmp_path / "in"], tmp_path / "site")
    (tmp_path / "site" / "stale.html").write_text("old")
    build_site([tmp_path / "in"], tmp_path / "site")  # a site of its own is rebuilt whole
    assert (tmp_path / "site" / MARKER).is_file() and not (tmp_path / "site" / "stale.html").exists()

def test_the_command_exits_2_naming_the_folder(tmp_path, capsys):
    from stratbench.cli import main

    (tmp_path / "empty").mkdir()
    assert main(["site", str(tmp_path / "empty"), "--out", str(tmp_path / "site")]) == 2
    assert "holds no results" in capsys.readouterr().err and not (tmp_path / "site").exists()
    _write_folder(tmp_path / "in" / "tricky", "d", "independent")
    assert main(["site", str(tmp_path / "in"), "--out", str(tmp_path / "site")]) == 0
    assert "1 experiment pages" in capsys.readouterr().out


def test_regenerate_rebuilds_the_site_last():
    from stratbench import regenerate

    names = list(regenerate.commands(ROOT, bench=False))
    assert names[-1] == "site" and "site" not in names[:-1]
    assert list(regenerate.commands(ROOT, ["quick"])) == ["quick", "site"]
    assert regenerate.commands(ROOT, ["site"])["site"][2:] == ["site", "results", "--out",
                                                               "results/site"]


def test_the_committed_site_shows_the_committed_results(tmp_path):
    """``results/site/`` is what ``stratbench site results --out results/site`` writes now."""
    committed = RESULTS / "site"
    build_site([RESULTS], tmp_path / "site")
    files = lambda root: sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file())
    rebuild = "rebuild it: stratbench regenerate site (or stratbench site results --out results/site)"
    assert files(committed) == files(tmp_path / "site"), rebuild
    stale = [name for name in files(committed)
             if (committed / name).read_bytes() != (tmp_path / "site" / name).read_bytes()]
    assert not stale, f"{rebuild}; stale: {stale[:10]}"


# --- the site in a browser -------------------------------------------------------------------

def _browser():
    """A headless chromium under Selenium, or a skip saying why there is none."""
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed "
                                    "(pip install selenium: the test extra has it)")
    from selenium.webdriver.chrome.service import Service

    browser = next(filter(None, map(shutil.which, ("chromium", "chromium-browser"))), None)
    driver = next(filter(None, [shutil.which("chromedriver"),
                                *[p for p in ("/usr/lib/chromium/chromedriver",)
                                  if os.path.exists(p)]]), None)
    if not browser or not driver:
        pytest.skip("no chromium and chromedriver on this machine (on Debian: apt-get install "
                    "chromium chromium-driver; .ci/run installs them)")
    options = webdriver.ChromeOptions()
    options.binary_location = browser  # with the driver's path too, Selenium Manager never runs
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--window-size=1400,1000", "--hide-scrollbars"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(executable_path=driver), options=options)


def _local_path(address: str) -> Path:
    return Path(unquote(urlparse(address).path))


def page_problems(browser, address: str) -> tuple[list[str], list[str]]:
    """Load a page; give its problems and the addresses of the site's pages it links."""
    browser.get(address)
    browser.execute_script("return document.readyState")
    problems = [f"console: {e['message']}" for e in browser.get_log("browser")
                if e["level"] in ("SEVERE", "ERROR")]
    images = browser.execute_script(
        "return Array.from(document.images).map(i => [i.src, i.complete, i.naturalWidth])")
    problems += [f"image not loaded: {src}" for src, complete, width in images
                 if not (complete and width > 0)]
    targets = browser.execute_script(
        "return Array.from(document.querySelectorAll('a[href], link[href], script[src]'))"
        ".map(e => [e.getAttribute('href') || e.getAttribute('src'), e.href || e.src])")
    pages = []
    for written, resolved in targets:
        if written.startswith("data:"):
            continue
        if written.startswith("#"):
            found = browser.execute_script("return !!document.getElementById(arguments[0])",
                                           unquote(written[1:]))
            problems += [] if found else [f"anchor without target: {written}"]
            continue
        if urlparse(resolved).scheme != "file":
            problems.append(f"link leaves the site: {written}")
            continue
        path = _local_path(resolved)
        if not path.is_file() or path.stat().st_size == 0:
            problems.append(f"missing file: {written}")
        elif path.suffix == ".html":
            pages.append(resolved.split("#")[0])
    return problems, pages


def _column(browser, table: str, key: str, visible_only: bool = False) -> list[str]:
    return browser.execute_script(
        "const t = document.getElementById(arguments[0]);"
        "const i = Array.from(t.tHead.rows[0].cells).findIndex(c => c.dataset.key === arguments[1]);"
        "return Array.from(t.tBodies[0].rows).filter(r => !arguments[2] || !r.hidden)"
        ".map(r => r.cells[i].dataset.value)", table, key, visible_only)


def _click_header(browser, table: str, key: str) -> None:
    browser.find_element("css selector", f'#{table} th[data-key="{key}"] button').click()


def _choose(browser, table: str, column: str, value: str) -> None:
    from selenium.webdriver.support.ui import Select

    Select(browser.find_element(
        "css selector", f'select[data-table="{table}"][data-column="{column}"]')
    ).select_by_value(value)


def _screenshots(browser, site: Path, where: Path) -> None:
    where.mkdir(parents=True, exist_ok=True)
    browser.set_window_size(1400, 1250)
    browser.get((site / "index.html").as_uri())
    browser.save_screenshot(str(where / "site-index.png"))
    browser.get((site / "mitchell" / "index.html").as_uri())
    _choose(browser, "fits-table", "layout_label", "jittered")
    _click_header(browser, "fits-table", "dim")
    browser.save_screenshot(str(where / "site-experiment.png"))


def test_the_site_in_a_headless_browser(tmp_path):
    browser = _browser()
    screenshots = os.environ.get(SCREENSHOTS_ENV)
    site = tmp_path / "site"
    build_site([RESULTS] if screenshots else [RESULTS / name for name in SITE_FOLDERS], site)
    try:
        # every page loads cleanly, and every link resolves (crawled from the index)
        queue, seen, problems = [(site / "index.html").as_uri()], set(), {}
        while queue:
            address = queue.pop()
            if address in seen:
                continue
            seen.add(address)
            found, linked = page_problems(browser, address)
            if found:
                problems[address] = found
            queue += linked
        assert not problems, problems
        assert len(seen) == 1 + len(list(site.glob("*/index.html")))

        # sorting reorders the rows: n ascending, then descending; a text column alphabetically
        browser.get((site / "mitchell" / "index.html").as_uri())
        written = _column(browser, "cells-table", "n")
        _click_header(browser, "cells-table", "n")
        ascending = _column(browser, "cells-table", "n")
        assert ascending != written and ascending == sorted(written, key=int)
        _click_header(browser, "cells-table", "n")
        assert _column(browser, "cells-table", "n") == sorted(written, key=int, reverse=True)
        _click_header(browser, "cells-table", "layout_label")
        layouts = _column(browser, "cells-table", "layout_label")
        assert layouts == sorted(layouts) and len(set(layouts)) > 1

        # a filter narrows the rows to exactly the CSV's rows that match, two filters further
        with (RESULTS / "mitchell" / "cells.csv").open(newline="") as handle:
            rows = list(csv.DictReader(handle))
        _choose(browser, "cells-table", "layout_label", "jittered")
        shown = _column(browser, "cells-table", "layout_label", visible_only=True)
        expected = sum(r["layout_label"] == "jittered" for r in rows)
        assert set(shown) == {"jittered"} and len(shown) == expected < len(rows)
        _choose(browser, "cells-table", "dim", "3")
        dims = _column(browser, "cells-table", "dim", visible_only=True)
        assert set(dims) == {"3"} and len(dims) == sum(
            r["layout_label"] == "jittered" and r["dim"] == "3" for r in rows) < expected
        count = browser.find_element("css selector", 'output[data-count-for="cells-table"]').text
        assert count == f"{len(dims)} of {len(rows)} rows"
        _choose(browser, "cells-table", "layout_label", "")
        _choose(browser, "cells-table", "dim", "")
        assert len(_column(browser, "cells-table", "n", visible_only=True)) == len(rows)
        assert not [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]

        # the checks can fail: a site with a picture gone is caught on its page
        picture = next((site / "mitchell" / "plots").glob("*.png"))
        picture.unlink()
        found, _ = page_problems(browser, (site / "mitchell" / "index.html").as_uri())
        assert any("image not loaded" in p and picture.name in p for p in found), found
        assert any(p.startswith("console:") for p in found), found
        assert any(p.startswith("missing file:") and picture.name in p for p in found), found
        if screenshots:
            shutil.copyfile(RESULTS / "mitchell" / "plots" / picture.name, picture)
            _screenshots(browser, site, Path(screenshots))
    finally:
        browser.quit()
