"""The example gallery: one page per script of examples/ (and examples/real/), generated when
the docs build.  Cheap scripts run during the build (their output and the figures they write
are shown); expensive ones show a figure committed to the repository, and library modules
(imported by the others) show their source only.  A script of examples/ missing from GALLERY
fails the build, so the gallery stays complete.
"""
from __future__ import annotations

import ast
import os

from sphinx.util import logging

LOG = logging.getLogger(__name__)

#: script -> (mode, arguments or committed figure, why)
#:   run:     executed during the build with the arguments
#:   figure:  not executed (too slow for the docs build); the committed figure is shown
#:   source:  a module the others import (or a model file for the command line)
GALLERY = {
    "msd.py": ("run", "msd.fmu", ""),
    "demo_rig.py": ("run", "--params updated --interface rigid --out .", ""),
    "rig_numbers.py": ("run", "", ""),
    "parts_rig.py": ("run", "", ""),
    "motor_rig.py": ("run", "", ""),
    "tune_controller.py": ("figure", "gallery/figures/tune_position_0.2s.png",
                           "thousands of loop evaluations and rig runs: 35 s with --quick, "
                           "which made the figure, minutes without"),
    "study_play.py": ("figure", "gallery/figures/study_play.png",
                      "a grid of rig runs: 1 min with --quick, which made the figure"),
    "study_speed.py": ("figure", "gallery/figures/study_speed.png",
                       "a grid of rig runs: 70 s with --quick, which made the figure"),
    "hpu_rig.py": ("figure", "hpu_rig.png",
                   "three linearisations and two 8.3 s runs of rigs with hoses, minutes"),
    "diagnose_demo.py": ("figure", "gallery/figures/diagnose_demo.png",
                         "a diagnosis with the full candidate library: 8.3 min on two "
                         "shared cores when the figure was made; the tutorial's step 4 runs "
                         "a short one during the build"),
    "cosim_split.py": ("source", "", "three FMUs and a sweep of masters and communication "
                       "steps, minutes; its table is in the README (Co-simulation)"),
    "multi_actuator_rig.py": ("source", "", "exports an N-actuator rig FMU (scale tests); "
                              "prints only timings"),
    "demo_rig_nofriction.py": ("source", "", "a MODEL.py for the command line "
                               "(hydromech diagnose examples/demo_rig_nofriction.py ...)"),
    "rig_recordings.py": ("source", "", "recordings with concealed effects, imported by the "
                          "tutorial, diagnose_demo.py and the tests"),
    "rig_studies.py": ("source", "", "what study_play.py, study_speed.py and "
                       "tune_controller.py share"),
    "emps_model.py": ("source", "", "the EMPS model of the real-recording diagnosis"),
    "real/_playback.py": ("source", "", "helper of the real-recording models"),
    "real/emps.py": ("source", "", "models of the real recordings in ../shared/data/real "
                     "(not in this repository, so not run here)"),
    "real/hydraulic_actuator.py": ("source", "", "as above"),
    "real/pneumatic_seal.py": ("source", "", "as above"),
    "real/robot_arm.py": ("source", "", "as above"),
    "real/servo_pendulum.py": ("source", "", "as above"),
}


def _doc(path) -> str:
    with open(path, encoding="utf-8") as f:
        tree = ast.parse(f.read())
    return ast.get_docstring(tree) or "(no docstring)"


def _indent(text, n=3):
    return "\n".join((" " * n + ln) if ln.strip() else "" for ln in text.splitlines())


def page(examples, script, mode, arg, why) -> str:
    path = os.path.join(examples, script)
    name = script.replace("/", ".")
    title = f"examples/{script}"
    lines = [f".. _gallery-{name}:", "", title, "=" * len(title), "", "::", "",
             _indent(_doc(path)), ""]
    if mode == "run":
        lines += ["Run while these pages were built:", "", f".. hm-example:: {script}"]
        if arg:
            lines.append(f"   :args: {arg}")
        lines.append("")
    elif mode == "figure":
        lines += [f"**Not run when the docs build** ({why}); the figure below was made by the "
                  "script and is committed to the repository.", "",
                  f".. hm-example:: {script}", "   :no-run:", f"   :figure: {arg}", ""]
    else:
        lines += [f"A module, not run on its own here: {why}.", ""]
    rel = os.path.relpath(path, os.path.join(os.path.dirname(examples), "docs", "gallery",
                                             "generated"))
    lines += [".. rubric:: Source", "", f".. literalinclude:: {rel}", "   :language: python",
              ""]
    return "\n".join(lines) + "\n"


def generate(app):
    examples = app.config.hm_examples_dir
    scripts = sorted(os.path.relpath(os.path.join(d, f), examples)
                     for d, _, files in os.walk(examples) for f in files
                     if f.endswith(".py") and "__pycache__" not in d)
    missing = [s for s in scripts if s not in GALLERY]
    if missing:
        LOG.warning(f"hm_gallery: examples/{', examples/'.join(missing)} not in the gallery "
                    "(add them to docs/_ext/hm_gallery.py GALLERY)")
    out = os.path.join(app.srcdir, "gallery", "generated")
    os.makedirs(out, exist_ok=True)
    rows, names = [], []
    for script in scripts:
        if script not in GALLERY:
            continue
        mode, arg, why = GALLERY[script]
        name = script.replace("/", ".")[:-3]
        names.append(name)
        text = page(examples, script, mode, arg, why)
        target = os.path.join(out, f"{name}.rst")
        if not (os.path.isfile(target) and open(target, encoding="utf-8").read() == text):
            with open(target, "w", encoding="utf-8") as f:
                f.write(text)
        first = _doc(os.path.join(examples, script)).split("\n\n")[0].replace("\n", " ")
        shown = {"run": "run at build time", "figure": "committed figure",
                 "source": "source"}[mode]
        rows.append((name, first, shown))
    idx = [".. list-table::", "   :header-rows: 1", "   :widths: 25 60 15", "",
           "   * - script", "     - what it does", "     - shown"]
    for name, first, shown in rows:
        idx += [f"   * - :doc:`examples/{name.replace('.', '/')}.py <generated/{name}>`",
                f"     - {first.replace('|', '/').replace('*', '')}", f"     - {shown}"]
    idx += ["", ".. toctree::", "   :hidden:", ""] + [f"   generated/{n}" for n in names] + [""]
    with open(os.path.join(app.srcdir, "gallery", "_index.rst.inc"), "w",
              encoding="utf-8") as f:
        f.write("\n".join(idx))


def setup(app):
    app.connect("builder-inited", generate)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
