"""``hm-exec``: run a block of Python while the page is built and show its code, what it
printed and the figures it drew (an executed notebook, one cell at a time).

The blocks of one page share one namespace and run in one working directory,
``<build>/_work/<page>/`` (FMUs and CSVs go there).  Each open matplotlib figure is saved to
``docs/_generated/figures/`` after the block and shown under it.  An exception fails the
page: it is reported as an error with the traceback, so ``sphinx -W`` stops the build.

Options: ``:hide-code:``, ``:hide-output:``, ``:figwidth:`` (e.g. ``90%``).

``hm-example`` (same machinery) runs a script of ``examples/`` as ``__main__`` with the
arguments of ``:args:`` in its own working directory and shows its output and the PNG files
it wrote; ``:no-run:`` with ``:figure:`` shows a figure committed to the repository instead.
"""
from __future__ import annotations

import contextlib
import io
import os
import re
import runpy
import sys
import time
import traceback

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

LOG = logging.getLogger(__name__)
FIG_DIR = "_generated/figures"


def _slug(docname: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", docname)


class _Runner:
    """The state of one page: namespace, working directory, figure counter."""

    def __init__(self, app, docname):
        self.ns = {"__name__": f"hm_exec_{_slug(docname)}"}
        self.cwd = os.path.join(app.outdir, "..", "_work", _slug(docname))
        os.makedirs(self.cwd, exist_ok=True)
        self.n_fig = 0
        self.seconds = 0.0


def _runner(directive) -> _Runner:
    env = directive.env
    r = env.temp_data.get("hm_exec_runner")        # temp_data is cleared for every page
    if r is None:
        r = env.temp_data["hm_exec_runner"] = _Runner(env.app, env.docname)
    return r


@contextlib.contextmanager
def _in(cwd):
    old = os.getcwd()
    os.chdir(cwd)
    try:
        yield
    finally:
        os.chdir(old)


def _save_figures(directive, runner, extra_pngs=(), open_figures=True):
    """Save every open figure (unless open_figures is False: then they are only closed) and
    copy the PNG files given under docs/_generated/figures; return the image nodes."""
    import shutil

    import matplotlib.pyplot as plt

    out = os.path.join(directive.env.srcdir, FIG_DIR)
    os.makedirs(out, exist_ok=True)
    width = directive.options.get("figwidth", "100%")
    images = []

    def node(fname):
        img = nodes.image(uri=f"/{FIG_DIR}/{fname}", alt=fname)
        img["width"] = width
        return img

    for num in (plt.get_fignums() if open_figures else []):
        runner.n_fig += 1
        fname = f"{_slug(directive.env.docname)}-{runner.n_fig}.png"
        plt.figure(num).savefig(os.path.join(out, fname), dpi=90, bbox_inches="tight")
        images.append(node(fname))
    plt.close("all")
    for path in extra_pngs:
        runner.n_fig += 1
        fname = f"{_slug(directive.env.docname)}-{runner.n_fig}-{os.path.basename(path)}"
        shutil.copyfile(path, os.path.join(out, fname))
        images.append(node(fname))
    return images


def _pngs(top) -> dict:
    """{path: mtime} of the PNG files under ``top``."""
    out = {}
    for d, _, files in os.walk(top):
        for f in files:
            if f.endswith(".png"):
                p = os.path.join(d, f)
                out[p] = os.path.getmtime(p)
    return out


def _output_nodes(text, hide):
    if hide or not text.strip():
        return []
    block = nodes.literal_block(text, text, language="text")
    block["classes"].append("hm-output")
    return [block]


class HmExec(SphinxDirective):
    has_content = True
    option_spec = {"hide-code": directives.flag, "hide-output": directives.flag,
                   "figwidth": directives.unchanged}

    def run(self):
        runner = _runner(self)
        code = "\n".join(self.content)
        buf = io.StringIO()
        t0 = time.perf_counter()
        before = _pngs(runner.cwd)
        try:
            with _in(runner.cwd), contextlib.redirect_stdout(buf):
                exec(compile(code, f"<{self.env.docname}:{self.lineno}>", "exec"), runner.ns)
        except Exception:          # noqa: BLE001 - the page fails with the traceback
            tb = traceback.format_exc()
            raise self.error(f"hm-exec block at line {self.lineno} of {self.env.docname} "
                             f"failed:\n{buf.getvalue()}\n{tb}") from None
        runner.seconds += time.perf_counter() - t0
        out = []
        if "hide-code" not in self.options:
            out.append(nodes.literal_block(code, code, language="python"))
        out += _output_nodes(buf.getvalue(), "hide-output" in self.options)
        after = _pngs(runner.cwd)
        written = sorted(p for p, m in after.items() if before.get(p) != m)
        out += _save_figures(self, runner, written)
        return out


class HmExample(SphinxDirective):
    """Show (and run) one script of examples/: ``.. hm-example:: msd.py``."""
    required_arguments = 1
    option_spec = {"args": directives.unchanged, "no-run": directives.flag,
                   "figure": directives.unchanged, "figwidth": directives.unchanged}

    def run(self):
        runner = _runner(self)
        examples = self.config.hm_examples_dir
        script = os.path.join(examples, self.arguments[0])
        if not os.path.isfile(script):
            raise self.error(f"hm-example: {script} does not exist")
        self.env.note_dependency(script)
        out = []
        if "no-run" not in self.options:
            args = self.options.get("args", "").split()
            cwd = os.path.join(runner.cwd, os.path.splitext(os.path.basename(script))[0])
            os.makedirs(cwd, exist_ok=True)
            before = _pngs(cwd)
            buf = io.StringIO()
            argv = sys.argv
            t0 = time.perf_counter()
            try:
                sys.argv = [script, *args]
                with _in(cwd), contextlib.redirect_stdout(buf):
                    try:
                        runpy.run_path(script, run_name="__main__")
                    except SystemExit as e:
                        if e.code not in (None, 0):
                            raise RuntimeError(f"exit status {e.code}") from None
            except Exception:      # noqa: BLE001
                raise self.error(f"hm-example {self.arguments[0]} {' '.join(args)} failed:\n"
                                 f"{buf.getvalue()}\n{traceback.format_exc()}") from None
            finally:
                sys.argv = argv
            dt = time.perf_counter() - t0
            runner.seconds += dt
            cmd = f"$ python examples/{self.arguments[0]} {' '.join(args)}".rstrip()
            text = f"{cmd}\n{buf.getvalue()}"
            out += _output_nodes(text, False)
            out.append(nodes.paragraph(text=f"(run while these pages were built: {dt:.1f} s)"))
            pngs = sorted(p for p, m in _pngs(cwd).items() if before.get(p) != m)
            # a script that saved its figures is shown by those files, not by pyplot's copy
            out += _save_figures(self, runner, pngs, open_figures=not pngs)
        if self.options.get("figure"):
            rel = self.options["figure"]
            path = os.path.join(self.env.srcdir, rel.lstrip("/"))
            if not os.path.isfile(path):
                raise self.error(f"hm-example: committed figure {rel} does not exist")
            img = nodes.image(uri="/" + rel.lstrip("/"), alt=os.path.basename(rel))
            img["width"] = self.options.get("figwidth", "100%")
            out.append(img)
        return out


def setup(app):
    app.add_config_value("hm_examples_dir", "", "env")
    app.add_directive("hm-exec", HmExec)
    app.add_directive("hm-example", HmExample)
    return {"version": "1", "parallel_read_safe": False, "parallel_write_safe": True}
