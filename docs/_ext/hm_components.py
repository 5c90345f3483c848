"""The component reference, generated from the declarations when the docs build.

For every Component class of ``hydromech.components.*`` one page
``components/generated/<module>.<Class>.rst``: the docstring as written, the equations the
class states (an instance is built with the defaults, or with the small example arguments of
EXAMPLE_ARGS for classes that need build-time data, and its ``equations()`` are rendered with
``sympy.latex``), the parameters with unit, default, range, tunability and fit range, the
build-time options (``Option``) with unit, default, valid values and description, the
internal variables, the ports and the full entries (``hydromech.references.REFERENCES``) of
the sources the class and module docstrings cite.  A class that cannot be instantiated, or
whose equations fail, or whose docstrings cite a key the registry does not list, fails the
build.

The registry itself is written to ``references.rst.inc`` (included by ``references.md``),
each entry under the label ``ref-<key>`` the component pages link to.
"""
from __future__ import annotations

import importlib
import inspect
import os
import re
import textwrap

import numpy as np
import sympy as sp
from sphinx.util import logging

LOG = logging.getLogger(__name__)

#: the component modules, in the package's own order (hydromech.components.__all__): a
#: module added there gets its pages without an edit here
MODULES = tuple(importlib.import_module("hydromech.components").__all__)

#: constructor arguments for classes whose build-time data has no default (or is large)
EXAMPLE_ARGS = {
    "ModalStructure": dict(M=np.diag([2.0, 1.0]), K=np.array([[3e4, -1e4], [-1e4, 1e4]]),
                           attachments={"tip": 1}, n_modes=2),
    "EulerBernoulliBeam": dict(n_el=4, n_modes=2),
    "FatigueProfile": dict(loads=[0.0, 1.0, -0.5, 0.0]),
    "TablePlayback": dict(times=[0.0, 1.0, 2.0], values=[0.0, 1.0, 0.0]),
    "TransferFunction": dict(num=[1.0], den=[0.01, 1.0]),
    "Line": dict(n=2),
    # a datasheet of a two-stage servo valve: 38 l/min at 35 bar per land, -90 deg at 120 Hz
    "DatasheetServoValve": dict(Q_N=38 / 60e3, dp_N=35e5, f_90=120.0),
}

INSTANCE = "c"


def component_classes():
    """[(module short name, class)] of every public Component class, in source order."""
    from hydromech.core import Component
    out = []
    for short in MODULES:
        mod = importlib.import_module(f"hydromech.components.{short}")
        classes = [c for n, c in vars(mod).items() if inspect.isclass(c) and not n.startswith("_")
                   and issubclass(c, Component) and c.__module__ == mod.__name__]
        classes.sort(key=lambda c: inspect.getsourcelines(c)[1])
        out += [(short, c) for c in classes]
    return out


def _tex_name(name: str) -> str:
    return sp.latex(sp.Symbol(name))


def pretty_symbol(name: str) -> str:
    """LaTeX of a model symbol without the instance prefix: ``c.port_a.p`` -> p_port_a,
    ``der(c.x)`` -> x dot, ``time`` -> t."""
    order = 0
    while name.startswith("der(") and name.endswith(")"):
        name, order = name[4:-1], order + 1
    if name == "time":
        base = "t"
    else:
        if name.startswith(INSTANCE + "."):
            name = name[len(INSTANCE) + 1:]
        parts = name.split(".")
        if len(parts) == 2:
            port = parts[0].replace("_", r"\_")
            base = rf"{{{_tex_name(parts[1])}}}_{{\mathrm{{{port}}}}}"
        else:
            base = _tex_name(name)
    if order == 1:
        return rf"\dot{{{base}}}"
    if order == 2:
        return rf"\ddot{{{base}}}"
    if order > 2:
        return rf"\frac{{d^{order}}}{{dt^{order}}} {base}"
    return base


def equation_latex(eq) -> str:
    names = {s: pretty_symbol(s.name) for s in eq.free_symbols if isinstance(s, sp.Symbol)}
    kw = dict(symbol_names=names, mul_symbol="dot")
    if isinstance(eq, sp.Equality):
        return f"{sp.latex(eq.lhs, **kw)} = {sp.latex(eq.rhs, **kw)}"
    return f"{sp.latex(eq, **kw)} = 0"


def _num(v) -> str:
    if v is None:
        return ""
    return f"{float(v):.6g}"


def _value(v) -> str:
    """An option's default as written in Python (floats shortened like the parameters')."""
    return _num(v) if isinstance(v, float) else repr(v)


def _range(info) -> str:
    lo, hi = info.min, info.max
    if lo is None and hi is None:
        return "any"
    left = ("[" if info.min_inclusive else "(") + (_num(lo) if lo is not None else "-inf")
    right = (_num(hi) if hi is not None else "inf") + ("]" if info.max_inclusive else ")")
    if lo is None:
        left = "(-inf"
    if hi is None:
        right = "inf)"
    return f"{left}, {right}"


def _cell(text) -> str:
    text = str(text).replace("\n", " ").strip()
    return text.replace("|", r"\|").replace("*", r"\*") if text else ".."


def _list_table(headers, rows, widths=None) -> list[str]:
    lines = [".. list-table::", "   :header-rows: 1"]
    if widths:
        lines.append(f"   :widths: {' '.join(map(str, widths))}")
    lines.append("")
    for row in [headers] + rows:
        for i, cell in enumerate(row):
            c = _cell(cell)
            c = ".." if c == ".." else c
            lines.append(f"   {'* -' if i == 0 else '  -'} {c if c != '..' else ''}".rstrip())
    lines.append("")
    return lines


def _code(text) -> list[str]:
    return [".. code-block:: text", ""] + ["   " + ln if ln.strip() else "" for ln in text.splitlines()] + [""]


def _references(cls) -> list[tuple[str, str, list[str]]]:
    """[(key, full citation, [locators])] of the sources the class and module docstrings cite
    (the style of ``hydromech.references``), each key once in the order of its first citation,
    class docstring first; the locators are the places cited, each once ('' dropped).  A key
    the registry does not list is an error naming the class."""
    from hydromech.references import REFERENCES, citations
    found: dict[str, list[str]] = {}
    for doc in (inspect.getdoc(cls) or "", inspect.getmodule(cls).__doc__ or ""):
        for key, locator in citations(doc):
            places = found.setdefault(key, [])
            if locator and locator not in places:
                places.append(locator)
    unknown = [k for k in found if k not in REFERENCES]
    if unknown:
        raise ValueError(f"{cls.__module__}.{cls.__qualname__}: its docstrings cite "
                         f"{', '.join(map(repr, unknown))}, not in hydromech.references."
                         f"REFERENCES")
    return [(key, REFERENCES[key], places) for key, places in found.items()]


def _escape(text: str) -> str:
    return text.replace("\\", "\\\\").replace("*", r"\*").replace("`", r"\`").replace("|", r"\|")


def page(short, cls) -> str:
    """The reST source of one component's page."""
    from hydromech.core import Component
    qual = f"hydromech.components.{short}.{cls.__name__}"
    args = EXAMPLE_ARGS.get(cls.__name__, {})
    obj = cls(INSTANCE, **args)
    eqs = obj.equations()
    doc = inspect.getdoc(cls) or "(no docstring)"
    title = f"{cls.__name__} ({short})"
    bases = [b for b in cls.__mro__[1:] if issubclass(b, Component)]
    lines = [f".. _component-{short}-{cls.__name__}:", "", title, "=" * len(title), "",
             f"``{qual}`` -- based on "
             + ", ".join(f"``{b.__name__}``" for b in bases[:-1] if b is not Component)
             + (", " if len(bases) > 1 else "") + "``Component``.", ""]
    # the signature Component.__init_subclass__ states from the options (or a class's own)
    sig = inspect.signature(cls)
    lines += [f"Constructor: ``{cls.__name__}{sig}``", ""]
    lines += [".. rubric:: Description", ""] + _code(doc)

    lines += [".. rubric:: Equations", ""]
    built = ", ".join(f"{k}={v!r}" if not isinstance(v, np.ndarray) else f"{k}=<{v.shape} array>"
                      for k, v in args.items())
    lines += [f"The equations an instance states (``{cls.__name__}('{INSTANCE}'"
              + (f", {_escape(built)}" if built else "") + ")``, its ``equations()`` rendered "
              "with ``sympy.latex``; a port variable carries the port as subscript, a dot is "
              "the time derivative, parameters and variables are named as declared):", ""]
    if not eqs:
        lines += ["(none: a partial model or a pure interface)", ""]
    for eq in eqs:
        lines += [".. math::", "", "   " + equation_latex(eq), ""]

    lines += [".. rubric:: Parameters", ""]
    if obj.params:
        rows = []
        for name, info in obj.params.items():
            fit = ("offset" if info.fit == "offset" else
                   f"x {info.fit[0]:g} .. {info.fit[1]:g}" if info.fit else "")
            rows.append([f"``{name}``", info.unit or "1", _num(info.value), _range(info),
                         "yes" if info.tunable else "no (structural)", fit, info.description])
        lines += _list_table(["name", "unit", "default", "valid range", "tunable",
                              "fit range (diagnosis)", "description"], rows,
                             [10, 8, 10, 14, 10, 12, 36])
    else:
        lines += ["(none)", ""]

    lines += [".. rubric:: Options", ""]
    options = cls.options()
    if options:
        lines += ["Build-time options (constructor keywords; changing one means building and "
                  "compiling again):", ""]
        rows = [[f"``{name}``", o.unit, "(required)" if o.required else _value(o.default),
                 o.allowed(), o.description] for name, o in options.items()]
        lines += _list_table(["name", "unit", "default", "valid values", "description"], rows,
                             [12, 8, 12, 20, 48])
    else:
        lines += ["(none)", ""]

    lines += [".. rubric:: Variables", ""]
    if obj.vars:
        rows = [[f"``{n}``", v.unit or "1", _num(v.start), _num(v.nominal), v.state_select,
                 v.description] for n, v in obj.vars.items()]
        lines += _list_table(["name", "unit", "start", "nominal", "state select",
                              "description"], rows, [12, 8, 8, 8, 10, 44])
    else:
        lines += ["(none besides the port variables)", ""]

    if obj.children:       # a composite: its parts, under full names <name>.<part>
        lines += [".. rubric:: Sub-components", ""]
        rows = [[f"``{n}``", f"``{type(c).__name__}``", f"``{c.name}``"]
                for n, c in obj.children.items()]
        lines += _list_table(["name", "class", f"full name in ``{INSTANCE}``"], rows,
                             [20, 30, 50])
    lines += [".. rubric:: Ports", ""]
    # exposed ports are a sub-component's connectors, shown as the composite's own
    ports = {**obj.ports, **obj.exposed}
    if ports:
        rows = []
        for n, p in ports.items():
            kind = getattr(p, "direction", None) or p.domain
            vs = []
            for attr, unit, desc, _ in p.across:
                vs.append(f"{attr if kind not in ('input', 'output') else 'value'} "
                          f"[{unit or '1'}] ({'across' if kind not in ('input', 'output') else kind})")
            for attr, unit, desc, _ in p.through:
                vs.append(f"{attr} [{unit or '1'}] (through, positive into the component)")
            if n in obj.exposed:
                vs.append(f"exposed: ``{p.full_name}``")
            rows.append([f"``{n}``", f"{type(p).__name__} ({kind})", "; ".join(vs)])
        lines += _list_table(["port", "connector", "variables"], rows, [14, 26, 60])
    else:
        lines += ["(none)", ""]

    lines += [".. rubric:: Reference", ""]
    refs = _references(cls)
    if refs:
        lines += ["The sources the docstrings of this class and its module cite "
                  "(:doc:`all references </references>`):", ""]
        for key, full, places in refs:
            where = (" Cited: " + "; ".join(_escape(p) for p in places) + ".") if places else ""
            lines += [f"* :ref:`[@{_escape(key)}] <ref-{key}>` {_escape(full)}{where}"]
        lines += [""]
    else:
        lines += ["The docstrings of this class and its module cite no source.", ""]
    return "\n".join(lines) + "\n"


def index(classes) -> str:
    lines = []
    for short in MODULES:
        mine = [c for s, c in classes if s == short]
        mod = importlib.import_module(f"hydromech.components.{short}")
        lines += [short, "-" * len(short), ""]
        first = (mod.__doc__ or "").strip().split("\n\n")[0]
        lines += [f"``hydromech.components.{short}``: " + _escape(re.sub(r"\s+", " ", first)),
                  ""]
        rows = [[f":doc:`{c.__name__} <generated/{short}.{c.__name__}>`",
                 (inspect.getdoc(c) or "").split("\n\n")[0].replace("\n", " ")]
                for c in mine]
        lines += _list_table(["component", "summary"], rows, [25, 75])
        lines += [".. toctree::", "   :hidden:", ""]
        lines += [f"   generated/{short}.{c.__name__}" for c in mine] + [""]
    return "\n".join(lines) + "\n"


def references_list() -> str:
    """The reST of the registry: every entry of hydromech.references.REFERENCES once, in its
    order, under the label ``ref-<key>``."""
    from hydromech.references import REFERENCES
    lines = []
    for key, full in REFERENCES.items():
        # one paragraph that opens with the key (an entry of its own starting "H. E." would
        # read as an enumerated list)
        lines += [f".. _ref-{key}:", "", f"``[@{key}]`` {_escape(full)}", ""]
    return "\n".join(lines) + "\n"


def _write(path, text):
    if os.path.isfile(path):
        with open(path, encoding="utf-8") as f:
            if f.read() == text:
                return
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def generate(app):
    out = os.path.join(app.srcdir, "components", "generated")
    os.makedirs(out, exist_ok=True)
    classes = component_classes()
    keep = set()
    for short, cls in classes:
        name = f"{short}.{cls.__name__}.rst"
        keep.add(name)
        _write(os.path.join(out, name), page(short, cls))
    for stale in set(os.listdir(out)) - keep:
        os.remove(os.path.join(out, stale))
    _write(os.path.join(app.srcdir, "components", "_index.rst.inc"), index(classes))
    _write(os.path.join(app.srcdir, "references.rst.inc"), references_list())
    LOG.info(f"hm_components: {len(classes)} component pages")


def setup(app):
    app.connect("builder-inited", generate)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
