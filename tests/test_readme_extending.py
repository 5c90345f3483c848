"""The README's "Extending hydromech" snippets run as written, in order, in one namespace,
and say what they claim: the component's spring law, the pass' states, the candidate found
by the structure alone, the composite's hierarchical names."""
import os
import re

import numpy as np

README = os.path.join(os.path.dirname(__file__), "..", "README.md")


def _snippets():
    text = open(README, encoding="utf-8").read()
    section = text.split("## Extending hydromech", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, re.S)


def test_the_extending_snippets_run_and_do_what_they_say(capsys):
    from hydromech.diagnose import candidates
    names, makers = list(candidates._NAMES), list(candidates._MAKERS)
    blocks = _snippets()
    assert len(blocks) == 4
    ns: dict = {}
    try:
        for code in blocks:
            exec(compile(code, README, "exec"), ns)
        out = capsys.readouterr().out.splitlines()
        # the pass: a mass on a spring has its position and velocity as states
        assert "states: m.s, m.v" in out[0] or "states: m.v, m.s" in out[0], out[0]
        # the effect: one candidate, placed on the spring by its type
        assert out[1] == "['spring_preload:k']"
        # the composite: its parts' states under their full names
        assert out[2] == "load.s, load.v, ram.chamber.p", out[2]
        assert ns["rig"]["ram.chamber"].params["V"].value == 2e-4
        # the piston's area bound to the composite's: one FMU parameter, ram.A
        params = {str(p) for p in ns["rig"].compile().params}
        assert "ram.A" in params and "ram.piston.A" not in params
        # the component's law, against the closed form f = c (s_b - s_a - l_0) + F_0
        for preloaded, F_0 in ((True, 3.0), (False, 0.0)):
            k = ns["PreloadedSpring"]("k2", c=200.0, F_0=3.0, l_0=0.05, preloaded=preloaded)
            f = {str(e.lhs): e.rhs for e in k.equations()}["k2.flange_b.f"]
            values = {k.flange_a.s: 0.0, k.flange_b.s: 0.25, k.c: 200.0, k.F_0: 3.0,
                      k.l_0: 0.05}
            assert np.isclose(float(f.subs(values)), 200.0 * (0.25 - 0.05) + F_0)
    finally:
        # the registry is the process' own: later tests see the library's effects only
        candidates._NAMES[:], candidates._MAKERS[:] = names, makers
