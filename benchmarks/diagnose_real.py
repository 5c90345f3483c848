"""The diagnosis on the REAL recordings of ../shared/data/real: each model of examples/real
(what a user writes from SOURCE.md's physics, the documented effect left out) is diagnosed
against its recording.  One table: dataset, documented effect, top answer, fitted vs published
value (within 25 %?; from the first
accepted effect that has such a parameter), the report's verdict, NRMSE before -> after per channel, wall time.
A failing diagnosis is a row too (its error in the answer column): the table shows what the
engine does on data nobody here simulated, whether right or wrong.

    python benchmarks/diagnose_real.py [--only NAME[,NAME]] [--quick] [--processes N]

--quick diagnoses excerpts (and one variant of the multi-run datasets); the table is written to
benchmarks/diagnose_real.md as well.  NAME: emps, pneumatic, pendulum, hydraulic, robot_arm,
or a variant such as pneumatic_3bar, pendulum_kp800.
"""
import argparse
import os
import sys
import tempfile
import time
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "examples", "real"))

import emps  # noqa: E402
import hydraulic_actuator  # noqa: E402
import pneumatic_seal  # noqa: E402
import robot_arm  # noqa: E402
import servo_pendulum  # noqa: E402

import hydromech  # noqa: E402


def _case(name, dataset, effect, build, rec, inputs, outputs, published, statistic=None):
    """published: [(label, reference value, parameter-name fragments to look for)];
    statistic: (label, function(diagnosis) -> values, references) where the reference is a
    statistic of the data rather than a model parameter (the same statistic of the improved
    model's added force is then compared)."""
    return dict(name=name, dataset=dataset, effect=effect, build=build, rec=rec,
                inputs=inputs, outputs=outputs, published=published, statistic=statistic)


def _mode_frequencies(refs):
    """The accepted effects' mode frequencies nearest to each documented one [cycles/sample]
    (every structural_mode added counts, not only the first)."""
    def fn(d):
        found = [float(v) for m in d.missing if m.effect == "structural_mode"
                 for k, v in m.parameters.items() if k == "frequency"]
        return tuple(min(found, key=lambda f: abs(f - r)) if found else float("nan")
                     for r in refs)
    return fn


def _author_levels(d):
    """The pneumatic author's statistic (SOURCE.md: mean of the friction force above / below
    its mean) of what the diagnosis added to the model's sensor force [N]."""
    ff = d.improved[:, 0] - d.nominal[:, 0]
    m = ff.mean()
    return float(ff[ff > m].mean()), float(ff[ff < m].mean())


FRICTION_POS = ("coulomb_pos", "f_c_pos", "tau_c_pos", "coulomb", "f_c", "friction_base")
FRICTION_NEG = ("coulomb_neg", "f_c_neg", "tau_c_neg", "coulomb", "f_c", "friction_base")
VISCOUS = ("viscous", "f_v", "d_v", "damping", "friction_viscous")
FREQ = ("f_mode", "frequency", "f_n", "f")


def cases(quick):
    """All (dataset, variant) cases; with quick, excerpts and one variant each."""
    out = []
    t1 = 8.0 if quick else None
    out.append(_case("emps", "EMPS", "Coulomb friction (asymmetric)",
                     lambda: emps.build(), lambda: emps.recording(t0=0.0, t1=t1),
                     emps.INPUTS, emps.OUTPUTS, [("Fc [N]", 20.39, ("coulomb",) + FRICTION_POS)]))
    for bar in ((3,) if quick else (1, 3, 5, 7)):
        up, down = pneumatic_seal.REFERENCE[bar]

        def rec(bar=bar):
            return pneumatic_seal.recording(bar=bar, t0=0.0, t1=25.0 if quick else None)

        def build(bar=bar, rec=rec):
            return pneumatic_seal.build(bar=bar, x0=float(rec()["x_rod"][0]))
        out.append(_case(f"pneumatic_{bar}bar", f"pneumatic seal {bar} bar",
                         "Coulomb seal friction (asymmetric)", build, rec,
                         pneumatic_seal.INPUTS, pneumatic_seal.OUTPUTS,
                         [("Fc+ [N]", up, FRICTION_POS), ("Fc- [N]", -down, FRICTION_NEG)],
                         ("author's FF above/below mean [N]", _author_levels, (up, down))))
    for kp in ((800,) if quick else (100, 200, 400, 800)):
        def rec(kp=kp):
            return servo_pendulum.recording(kp=kp, t1=2.5 if quick else None)

        def build(rec=rec):
            return servo_pendulum.build(phi0=float(rec()["phi"][0]))
        m1 = servo_pendulum.M1
        out.append(_case(f"pendulum_kp{kp}", f"servo pendulum kp {kp} (free swing)",
                         "gearbox Coulomb + viscous friction", build, rec, [],
                         servo_pendulum.OUTPUTS,
                         [("Fc [N m]", m1["friction_base"], FRICTION_POS),
                          ("b [N m s/rad]", m1["friction_viscous"], VISCOUS)]))
    out.append(_case("hydraulic", "hydraulic actuator (Ts = 1 s/sample)",
                     "arm mode ~0.035 cycles/sample, dead time",
                     lambda: hydraulic_actuator.build(), lambda: hydraulic_actuator.recording(),
                     hydraulic_actuator.INPUTS, hydraulic_actuator.OUTPUTS,
                     [("f [cyc/sample]", 0.035, FREQ)],
                     ("modes [cyc/sample]", _mode_frequencies((0.035,)), (0.035,))))
    out.append(_case("robot_arm", "DaISy flexible arm (Ts = 1 s/sample)",
                     "2 modes 0.058, 0.127 cycles/sample",
                     lambda: robot_arm.build(), lambda: robot_arm.recording(),
                     robot_arm.INPUTS, robot_arm.OUTPUTS,
                     [("f1 [cyc/sample]", 0.058, FREQ)],
                     ("modes [cyc/sample]", _mode_frequencies((0.058, 0.127)), (0.058, 0.127))))
    return out


def _lookup(params, fragments):
    """The value of the first parameter whose name (lower case) equals, then contains, one of
    ``fragments`` (containment only for fragments of 3 or more letters: 'f' is no match for
    'f_scale')."""
    low = {k.lower(): v for k, v in params.items()}
    for frag in fragments:
        if frag in low:
            return low[frag]
    for frag in (f for f in fragments if len(f) >= 3):
        for k, v in low.items():
            if frag in k:
                return v
    return None


def run(case, work, processes):
    """Diagnose one case; returns the table row (dict of strings)."""
    row = dict(name=case["name"], dataset=case["dataset"], effect=case["effect"],
               answer="-", fitted="-", within="-", verdict="-", nrmse="-", elapsed="-")
    t0 = time.perf_counter()
    try:
        rec = case["rec"]()
        d = hydromech.diagnose(case["build"](), rec, inputs=case["inputs"],
                               outputs=case["outputs"], progress=False, processes=processes,
                               workdir=os.path.join(work, case["name"]))
    except Exception as exc:                  # the table shows failures, it does not stop
        row["answer"] = f"ERROR {type(exc).__name__}: {str(exc).splitlines()[0][:90]}"
        row["elapsed"] = f"{time.perf_counter() - t0:.0f}"
        traceback.print_exc(file=sys.stderr)
        return row
    row["elapsed"] = f"{time.perf_counter() - t0:.0f}"
    row["answer"] = "; ".join(f"{i}. {m.effect} at {m.component}"
                              for i, m in enumerate(d.missing, 1)) or "none"
    fits, oks = [], []
    for label, ref, frags in case["published"]:
        # the first accepted effect that carries such a parameter (the top one if it does)
        got = next((v for m in d.missing if (v := _lookup(m.parameters, frags)) is not None),
                   None)
        if got is None:
            fits.append(f"{label} - / {ref:.4g}")
            continue
        got = abs(float(got))
        ok = abs(got - ref) <= 0.25 * abs(ref)
        oks.append(ok)
        fits.append(f"{label} {got:.4g} / {ref:.4g}")
    if case.get("statistic") and d.missing:
        label, fn, refs = case["statistic"]
        vals = fn(d)
        good = all(abs(v - r) <= 0.25 * abs(r) for v, r in zip(vals, refs))
        fits.append(f"{label} " + ", ".join(f"{v:.3g}" for v in vals) + " / "
                    + ", ".join(f"{r:.3g}" for r in refs) + (" (ok)" if good else " (off)"))
    row["fitted"] = "; ".join(fits)
    row["within"] = ("yes" if all(oks) else "no") if oks else "-"
    js = d.to_json()
    row["verdict"] = str(js.get("verdict", getattr(d, "verdict", "-")))
    row["nrmse"] = "; ".join(f"{c} {d.nrmse_before[c]:.3g} -> {d.nrmse_after[c]:.3g}"
                             for c in d.channels)
    return row


COLUMNS = [("dataset", "dataset"), ("effect", "documented effect"), ("answer", "answer (ranked)"),
           ("fitted", "fitted / published"), ("within", "within 25 %"),
           ("verdict", "verdict"), ("nrmse", "NRMSE before -> after"), ("elapsed", "s")]


def table(rows) -> str:
    """Markdown table of the rows."""
    lines = ["| " + " | ".join(h for _, h in COLUMNS) + " |",
             "|" + "|".join("---" for _ in COLUMNS) + "|"]
    for r in rows:
        lines.append("| " + " | ".join(str(r[k]).replace("|", "/") for k, _ in COLUMNS) + " |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="comma-separated case names or prefixes")
    ap.add_argument("--quick", action="store_true", help="excerpts, one variant per dataset")
    ap.add_argument("--processes", type=int, default=2, help="diagnosis worker processes")
    ap.add_argument("--out", default=os.path.join(HERE, "diagnose_real.md"))
    args = ap.parse_args(argv)
    chosen = cases(args.quick)
    if args.only:
        keys = [k.strip() for k in args.only.split(",") if k.strip()]
        chosen = [c for c in chosen if any(c["name"].startswith(k) for k in keys)]
    work = tempfile.mkdtemp(prefix="diagnose_real_")
    rows = []
    for c in chosen:
        print(f"... {c['name']}", file=sys.stderr, flush=True)
        rows.append(run(c, work, args.processes))
        print(table(rows[-1:]).splitlines()[-1], flush=True)
    text = table(rows)
    print()
    print(text)
    head = (f"# Diagnosis on the real recordings\n\n`python benchmarks/diagnose_real.py"
            f"{' --quick' if args.quick else ''}{' --only ' + args.only if args.only else ''}"
            f" --processes {args.processes}` ({time.strftime('%Y-%m-%d %H:%M')}, hydromech "
            f"{getattr(hydromech, '__version__', '?')})\n\n")
    with open(args.out, "w") as fh:
        fh.write(head + text + "\n")
    return rows


if __name__ == "__main__":
    main()
