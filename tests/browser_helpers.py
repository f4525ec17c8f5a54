"""Headless Debian Chromium (Selenium) for the console tests: one script call per action.

Selenium's per-element calls and its emulated mouse wait on rendered frames, and a
GPU-less Chromium renders the WebGL scene at a few frames per second here, slower still
on a busy host; a script call waits only for the page's main thread.
"""

from __future__ import annotations

import os

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from serve_helpers import wait_until

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
ANIMATION_FPS = 5
_THROTTLE_RAF = f"""(() => {{
  const raf = window.requestAnimationFrame.bind(window), caf = window.cancelAnimationFrame.bind(window);
  const pending = new Map();  // our id -> [timeout id, frame id]
  let next = 1;
  window.requestAnimationFrame = (cb) => {{
    const id = next++;
    const entry = [setTimeout(() => {{ entry[1] = raf((t) => {{ pending.delete(id); cb(t); }}); }},
                              {1000 // ANIMATION_FPS}), 0];
    pending.set(id, entry);
    return id;
  }};
  window.cancelAnimationFrame = (id) => {{
    const e = pending.get(id);
    if (e) {{ clearTimeout(e[0]); if (e[1]) caf(e[1]); pending.delete(id); }}
  }};
}})();"""


# The console's 3D view out of the viewport: viser then stops drawing it (its own
# "canvas not in view" path, as for a view scrolled off-screen) while the page still
# receives and applies every message, scene poses included. Measured beside `serve` on a
# 2-core host: a script call waited 1.7-2.8 s (median) for the page with the view drawn and
# 17 ms without; the GPU-less renderer drew 0.5-1.2 frames/s of the 82 k-triangle robot.
_SCENE_OUT_OF_VIEW = """(() => {
  const park = () => {
    for (const c of document.querySelectorAll('canvas')) {
      let el = c;  // up to viser's in-view wrapper: position relative, z-index 0
      const wrapper = (e) => e.style && e.style.zIndex === '0' && e.style.position === 'relative';
      while (el && !wrapper(el)) el = el.parentElement;
      if (el && el.style.transform === '') el.style.transform = 'translateX(-100000px)';
    }
  };
  setInterval(park, 200);
})();"""


def new_browser(scene: bool = True) -> webdriver.Chrome:
    """Headless Chromium; ``scene=False`` leaves the console's 3D view out of view, for tests
    of the panels (what they click and read), so that the renderer is not drawing meanwhile."""
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
              "--disable-component-update", "--disable-sync", "--no-first-run",
              ):  # fmt: skip
        opts.add_argument(a)
    # Chromium rasterises WebGL in software here, so the page's cost grows with its pixels:
    # 700x480 ran two console tests in 55 s where 1000x700 took 77 s (same host, same load).
    # The README screenshot (`make screenshot`) keeps the larger window.
    opts.add_argument("--window-size=" + ("1000,700" if os.environ.get("LTA_SCREENSHOT") else "700,480"))
    d = webdriver.Chrome(options=opts, service=Service(CHROMEDRIVER))
    if not os.environ.get("LTA_SCREENSHOT"):
        # The page's animation frames at ANIMATION_FPS, not 60: the software-rasterised scene
        # otherwise keeps a core busy (measured: 85-100 % of one, beside a service on 2 cores)
        # and starves the service and the dataset encoder. Still real frames of the real scene.
        d.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": _THROTTLE_RAF})
    if not scene:
        d.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": _SCENE_OUT_OF_VIEW})
    # A starved renderer is slow, not wrong: one script call may wait for it this long.
    d.set_script_timeout(120)
    d.set_page_load_timeout(120)
    return d


def page_has(d: webdriver.Chrome, text: str) -> bool:
    return bool(d.execute_script("return document.body.innerText.includes(arguments[0])", text))


def click(d: webdriver.Chrome, text: str) -> None:
    """Click the visible, enabled button whose label contains ``text``, from the page
    (waiting for one: a button the server has just enabled takes a moment to arrive).

    ``HTMLElement.click()`` dispatches a real click event that the console's React
    handlers receive; Selenium's emulated mouse does the same but waits on rendered frames.
    """
    wait_until(
        lambda: d.execute_script(
            "const b = [...document.querySelectorAll('button')]"
            ".find(b => b.textContent.includes(arguments[0]) && b.offsetParent !== null && !b.disabled);"
            "if (!b) return false; b.click(); return true;",
            text,
        ),
        f"button {text!r}",
    )


def type_into_labelled(d: webdriver.Chrome, label: str, text: str) -> None:
    """Type into the first input after the label containing ``label`` (a React-controlled
    input): set its value with the native setter and dispatch the ``input`` event."""
    wait_until(
        lambda: d.execute_script(
            "const l = [...document.querySelectorAll('label')]"
            "  .find(l => l.textContent.includes(arguments[0]));"
            "if (!l) return false;"
            "const el = [...document.querySelectorAll('input')].find("
            "  i => l.compareDocumentPosition(i) & Node.DOCUMENT_POSITION_FOLLOWING);"
            "if (!el) return false;"
            "Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set.call(el, arguments[1]);"
            "el.dispatchEvent(new Event('input', {bubbles: true})); return true;",
            label,
            text,
        ),
        f"the {label!r} field",
    )


def upload(d: webdriver.Chrome, name: str, content: str) -> None:
    """Hand the page's file input a file, as a user picking it would (one script call)."""
    wait_until(
        lambda: d.execute_script(
            "const inp = document.querySelector('input[type=file]'); if (!inp) return false;"
            "const dt = new DataTransfer();"
            "dt.items.add(new File([arguments[1]], arguments[0], {type: 'application/octet-stream'}));"
            "inp.files = dt.files; inp.dispatchEvent(new Event('change', {bubbles: true})); return true;",
            name,
            content,
        ),
        "the upload input",
    )
