"""Child-process driver: run FMI call sequences on an FMU binary and print their traces.

    python fmi_driver.py <binary.so>   < {"meta": ..., "sequences": [[op, ...], ...]}

Writes a JSON list with one trace per sequence to stdout.  Sequences run with unsafe=True:
they may call freed instances and states.  A crash of the binary ends this process with a
signal (or a sanitizer report on stderr), which the parent test turns into a failure showing the
sequence.  Imports only the standard library, so that it starts fast, also under a preloaded
AddressSanitizer runtime.
"""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import fmi_ops  # noqa: E402


def main() -> int:
    job = json.loads(sys.stdin.read())
    lib = fmi_ops.load(sys.argv[1])
    traces = []
    for k, seq in enumerate(job["sequences"]):
        # say which sequence is running, so a crash can be traced to it
        print(f"sequence {k}: {json.dumps(seq)}", file=sys.stderr, flush=True)
        runner = fmi_ops.Runner(lib, job["meta"], unsafe=True)
        traces.append(runner.run(seq))
        runner.close()
    json.dump(traces, sys.stdout)
    return 0


if __name__ == "__main__":
    sys.exit(main())
