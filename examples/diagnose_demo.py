"""The diagnosis end to end on one case: a recording of the demonstration rig in which the
rod friction is concealed, diagnosed against the friction-free model.

    python examples/diagnose_demo.py [--effect friction] [--out diagnose_demo]

It writes the recording (CSV), runs ``hydromech diagnose`` on it and leaves report.json,
report.html and the improved FMU in the output directory.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from rig_recordings import PROOF_CASES, make_recording, proof_truth  # noqa: E402

from hydromech.cli import main as cli  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--effect", default="friction", choices=list(PROOF_CASES))
    ap.add_argument("--kind", default=None, choices=["fatigue", "sweep", "wide_sweep", "sine"],
                    help="excitation (default: the proof case's)")
    ap.add_argument("--out", default="diagnose_demo")
    args = ap.parse_args(argv)
    kind, _, _, _, rig = proof_truth(args.effect)
    if rig:
        ap.error(f"the {args.effect} case runs the rig with {rig}, which demo_rig_nofriction.py "
                 "does not; run it with benchmarks/diagnose_cases.py --effects "
                 f"{args.effect}")
    os.makedirs(args.out, exist_ok=True)
    csv = os.path.join(args.out, f"recording_{args.effect}.csv")
    make_recording(args.effect, csv, kind=args.kind or kind, friction=False)
    model = os.path.join(os.path.dirname(os.path.abspath(__file__)), "demo_rig_nofriction.py")
    return cli(["diagnose", model, csv, "--inputs", "reference", "--outputs",
                "x_piston,F_loadcell,p_A,p_B", "--report", os.path.join(args.out, "report")])


if __name__ == "__main__":
    sys.exit(main())
