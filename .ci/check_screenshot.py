"""Check that a built page rendered in headless Chromium: every <img> of its HTML exists on
disk and is a readable image, Chromium loaded each of them (naturalWidth > 0, read from the
DOM that `chromium --dump-dom` printed for the probe page .ci/docs writes), and the
screenshots are not blank.

    python .ci/check_screenshot.py PAGE.html DOM.txt MIN_IMAGES SHOT.png [SHOT.png ...]
"""
import os
import re
import sys
from html.parser import HTMLParser

import numpy as np
from PIL import Image


class _Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.src = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.src.append(dict(attrs).get("src", ""))


def main(html, dom, min_images, *shots):
    failures = []
    parser = _Images()
    with open(html, encoding="utf-8") as f:
        parser.feed(f.read())
    if len(parser.src) < int(min_images):
        failures.append(f"{html}: {len(parser.src)} images, expected at least {min_images}")
    for src in parser.src:
        path = os.path.normpath(os.path.join(os.path.dirname(html), src))
        if src.startswith(("http:", "https:", "data:")) or not os.path.isfile(path):
            failures.append(f"{html}: image {src} is not on disk ({path})")
            continue
        with Image.open(path) as im:
            im.verify()
    with open(dom, encoding="utf-8", errors="replace") as f:
        text = f.read()
    m = re.search(r"HM-IMAGES (\d+) LOADED (\d+)(.*?)HM-END", text, re.S)
    if not m:
        failures.append(f"{dom}: the probe page did not report (Chromium did not load {html})")
    else:
        n, ok = int(m.group(1)), int(m.group(2))
        print(f"{html}: Chromium loaded {ok} of {n} images")
        if n != len(parser.src) or ok != n:
            failures.append(f"{html}: Chromium loaded {ok} of {n} images "
                            f"({len(parser.src)} in the HTML):{m.group(3).strip()}")
    for png in shots:
        if not os.path.isfile(png):
            failures.append(f"{png}: no screenshot")
            continue
        a = np.asarray(Image.open(png).convert("RGB"), dtype=float)
        ink = np.mean(a.min(axis=2) < 200)          # share of pixels that are not background
        print(f"{png}: {a.shape[1]}x{a.shape[0]}, pixel std {a.std():.1f}, ink {ink:.3f}")
        if a.std() < 10 or ink < 0.01:
            failures.append(f"{png}: blank (pixel std {a.std():.1f}, ink {ink:.3f})")
    for f in failures:
        print("FAIL", f)
    print("screenshot check of", html, "failed" if failures else "passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
