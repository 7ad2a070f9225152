"""`subdiv explore` in a real browser: headless Chromium (Debian's
`chromium`) driven by Playwright, against the `subdiv` binary that
`cargo test` built (target/debug/subdiv, or $SUBDIV_EXPLORE_BIN).

It moves the μ slider with the keyboard and checks that the curve redraws
with the points `subdiv refine` gives for the new μ and that the analysis
panel shows the Hölder bracket `subdiv analyze --json` gives; that the
"Copy as command" lines run and reproduce the page; that a bad mask shows
the CLI's message beside the mask while the server keeps serving. Without
a browser, Playwright or the binary the test is skipped, and with CI=true
it fails.
"""

import json
import os
import shlex
import subprocess
import time
from fractions import Fraction
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = os.environ.get("SUBDIV_CHROMIUM", "/usr/bin/chromium")
BIN = Path(os.environ.get("SUBDIV_EXPLORE_BIN", ROOT / "target" / "debug" / "subdiv"))
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


def _missing(what: str) -> None:
    if os.environ.get("CI") == "true":
        pytest.fail(f"CI=true but {what}")
    pytest.skip(what)


@pytest.fixture(scope="module")
def server():
    if not BIN.exists():
        _missing(f"no subdiv binary at {BIN} (run cargo test or cargo build first)")
    proc = subprocess.Popen(
        [str(BIN), "explore", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    url = proc.stdout.readline().strip()
    assert url.startswith("http://127.0.0.1:"), url
    yield url
    proc.send_signal(2)  # SIGINT: stops cleanly
    assert proc.wait(timeout=20) == 0, proc.stderr.read()


@pytest.fixture(scope="module")
def page(server):
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("Playwright is not installed (pip install playwright)")
    if not Path(CHROMIUM).exists():
        _missing(f"no Chromium at {CHROMIUM} (apt-get install chromium)")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        pg = browser.new_page(viewport={"width": 1280, "height": 1000})
        pg.goto(server)
        yield pg
        browser.close()


def run_cli(line: str) -> str:
    words = shlex.split(line)
    assert words[0] == "subdiv", line
    out = subprocess.run([str(BIN), *words[1:]], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, f"{line}: {out.stderr}"
    return out.stdout


def csv_values(text: str) -> list:
    vals = []
    for line in text.splitlines():
        try:
            vals.extend(float(x) for x in line.split(","))
        except ValueError:
            continue  # a header line
    return vals


def wait_ready(page, seq_after: int) -> None:
    """Waits until the page has answered a view newer than `seq_after`."""
    page.wait_for_function(
        """(s) => window.explore.seq > s && window.explore.refine
            && document.getElementById('analysis-panel').dataset.state === 'ready'
            && window.explore.refine.commands.refine === document.getElementById('cmd-refine').textContent""",
        arg=seq_after,
        timeout=60_000,
    )


def test_explore_mu_slider_redraws_and_matches_the_cli(page):
    wait_ready(page, 0)
    draws0 = int(page.get_attribute("#curve", "data-draws"))
    seq0 = page.evaluate("window.explore.seq")
    # Move μ from 0.1 down to 0.05: 20 steps of 0.0025, as a user would.
    page.focus("#mu-slider")
    for _ in range(20):
        page.keyboard.press("ArrowLeft")
    page.wait_for_function("document.getElementById('mu').value === '0.05'")
    wait_ready(page, seq0)
    page.wait_for_function(
        "window.explore.analysis && window.explore.analysis.scheme === 'binary P(1,0,1/20)'",
        timeout=60_000,
    )
    assert int(page.get_attribute("#curve", "data-draws")) > draws0
    refine = page.evaluate("window.explore.refine")
    assert "--mu 0.05" in refine["commands"]["refine"]
    # The curve's points are subdiv refine's for μ = 0.05.
    cli = csv_values(
        run_cli("subdiv refine --m 1 --n 0 --mu 0.05 --levels 4 --boundary trim --input assets/table3.csv --backend cpu")
    )
    assert refine["values"] == cli
    # The Hölder bracket on the page is subdiv analyze's.
    want = json.loads(run_cli("subdiv analyze --m 1 --n 0 --mu 0.05 --json"))["holder"]
    got_lower = float(page.get_attribute("#holder", "data-lower"))
    got_upper = float(page.get_attribute("#holder", "data-upper"))
    assert (got_lower, got_upper) == (want["lower"], want["upper"])
    text = page.inner_text("#analysis")
    assert "PROVED" in text.upper() and "sum rules" in text
    # "Copy as command" gives lines that run and reproduce the view.
    page.click("#copy")
    page.wait_for_function("window.explore.copied !== null")
    refine_line, analyze_line = page.evaluate("window.explore.copied").split("\n")
    assert csv_values(run_cli(refine_line)) == refine["values"]
    assert json.loads(run_cli(analyze_line)) == page.evaluate("window.explore.analysis")
    # The sweep strip: per sample μ of the slider, the largest k with C^k
    # proved by `subdiv analyze --sweep-mu` (the command it shows).
    page.wait_for_function("document.getElementById('sweep').dataset.classes !== undefined", timeout=120_000)
    shown = json.loads(page.get_attribute("#sweep", "data-classes"))
    sweep_line = page.evaluate("window.explore.sweep.command")
    sweep = json.loads(run_cli(sweep_line))["sweep"]
    lo, hi, step = (float(Fraction(x)) for x in sweep["range"])
    n = round((hi - lo) / step) + 1
    want = []
    for i in range(n):
        mu = lo + i * step
        ks = [iv["k"] for iv in sweep["intervals"] if any(a - 1e-12 <= mu <= b + 1e-12 for a, b in iv["proved"])]
        want.append(max(ks, default=-1))
    assert shown == want
    # The papers' claims about P(1,0,0.05), with the server's verdicts, in the panel.
    page.wait_for_function("window.explore.claims && window.explore.claims.claims.length > 0", timeout=120_000)
    claims = page.evaluate("window.explore.claims.claims")
    assert "thm-2.1" in [c["id"] for c in claims]
    assert page.locator("#claims tr").count() == len(claims)
    shots = Path(os.environ.get("SUBDIV_EXPLORE_SHOTS", "/tmp"))
    page.screenshot(path=str(shots / "explore-mu-0.05.png"), full_page=True)


def test_explore_bad_mask_shows_the_error_and_the_server_keeps_serving(page):
    page.select_option("#scheme", "custom")
    page.fill("#mask", '{"arity": 2, "masks": [{"lo": 0, "coeffs": [1, 0.5]}]}')
    page.wait_for_function(
        "document.querySelector('.err[data-for=mask]').textContent.includes('sum rules')",
        timeout=30_000,
    )
    assert "invalid" in page.get_attribute("#mask", "class")
    # A good mask again: the panels come back.
    seq = page.evaluate("window.explore.seq")
    page.fill("#mask", '{"arity": 2, "masks": [{"lo": -3, "coeffs": ["-1/16", 0, "9/16", 1, "9/16", 0, "-1/16"]}]}')
    wait_ready(page, seq)
    assert page.inner_text(".err[data-for=mask]") == ""
    assert page.evaluate("window.explore.analysis.holder.exact") == "2"


def test_explore_mu_change_latency(page):
    """Median and p95 over 100 μ slider moves, from the change to the curve
    drawn as the page measures it (printed, not asserted: a loaded machine
    is slower, and the numbers are not a correctness check)."""
    page.select_option("#scheme", "binary")
    wait_ready(page, page.evaluate("window.explore.seq") - 1)
    page.evaluate("window.explore.latencies = []")
    page.focus("#mu-slider")
    for k in range(100):
        draws = int(page.get_attribute("#curve", "data-draws"))
        page.keyboard.press("ArrowRight" if k % 2 else "ArrowLeft")
        page.wait_for_function(f"Number(document.getElementById('curve').dataset.draws) > {draws}")
    times = sorted(page.evaluate("window.explore.latencies"))
    assert len(times) >= 100
    print(f"mu change to curve drawn: median {times[len(times) // 2]:.1f} ms, p95 {times[int(len(times) * 0.95)]:.1f} ms over {len(times)} moves")
