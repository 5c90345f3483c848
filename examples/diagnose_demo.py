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

from rig_recordings import make_recording  # noqa: E402

from hydromech.cli import main as cli  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--effect", default="friction")
    ap.add_argument("--kind", default="fatigue", choices=["fatigue", "sweep", "sine"])
    ap.add_argument("--out", default="diagnose_demo")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    csv = os.path.join(args.out, f"recording_{args.effect}.csv")
    make_recording(args.effect, csv, kind=args.kind, friction=False)
    model = os.path.join(os.path.dirname(os.path.abspath(__file__)), "demo_rig_nofriction.py")
    return cli(["diagnose", model, csv, "--inputs", "reference", "--outputs",
                "x_piston,F_loadcell,p_A,p_B", "--report", os.path.join(args.out, "report")])


if __name__ == "__main__":
    sys.exit(main())
