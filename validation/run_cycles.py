#!/usr/bin/env python3
"""Drive any build of the VehicleBody FMU through drive cycles with fmpy, judged as verify does.

    python validation/run_cycles.py [FMU] [--cycle NAME|FILE]... [--set NAME=VALUE]...
                                    [--strict] [--json OUT] [--out DIR] [--step H]

FMU defaults to $VEHICLE_BODY_FMU, else fmus/VehicleBody.fmu. For each cycle (default: udds,
hwfet, wltc_class2): the demand's peaks read the two ways `vehicle-body verify` reads them
(exact over the interpolant, and at the 1 Hz samples), then a closed-loop run of the FMU (a
feedforward + PI driver stepping FMU2Slave every H seconds within the FMU's limit parameters).
The verdict is verify's: a cycle fails when the closed loop leaves the EPA tolerance (+-2 mph
within +-1 s) or the car cannot drive at all; a demand peak above a limit is a limit_exceeded
finding, and a failure only with --strict. --set NAME=VALUE sets a parameter (or theta) of the
FMU; the demand and the driver use the values read back from it.

Exit status, as verify's: 0 every verdict passes; 1 a verdict fails; 2 bad input or usage, or an
FMU that cannot be loaded. Writes DIR/<cycle>.png, and with --json the summary.json keys both
compute. Needs only fmpy, numpy and matplotlib.
"""
import argparse
import hashlib
import json
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import vehicle as V  # noqa: E402

EXIT_PASS, EXIT_FAIL, EXIT_ERROR = 0, 1, 2


def _default_fmu() -> Path:
    return Path(os.environ.get("VEHICLE_BODY_FMU", V.ROOT / "fmus" / "VehicleBody.fmu"))


def _platforms(fmu: Path) -> list:
    import zipfile

    with zipfile.ZipFile(fmu) as z:
        return sorted({n.split("/")[1] for n in z.namelist()
                       if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[1]})


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("fmu", type=Path, nargs="?", default=None,
                        help="the FMU (default: $VEHICLE_BODY_FMU, else fmus/VehicleBody.fmu)")
    parser.add_argument("--cycle", action="append", default=None, metavar="NAME|FILE",
                        help="udds, hwfet, wltc_class2 or a CSV file with time_s and speed_kmh "
                             "(repeatable; default: the three)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="a parameter of the FMU, or theta (repeatable)")
    parser.add_argument("--strict", action="store_true",
                        help="fail a cycle on any demand peak over a limit")
    parser.add_argument("--json", type=Path, default=None, metavar="OUT",
                        help="write the verdicts, findings and demand peaks as summary.json does")
    parser.add_argument("--out", type=Path, default=Path("out/cycles"),
                        help="where to write the PNG plots (default: out/cycles)")
    parser.add_argument("--step", type=float, default=0.1,
                        help="communication step of the closed loop, s (default: 0.1)")
    args = parser.parse_args(argv)
    fmu = args.fmu or _default_fmu()
    if not fmu.is_file():
        print(f"error: {fmu} is not a file", file=sys.stderr)
        return EXIT_ERROR
    if not (args.step > 0 and abs(round(1.0 / args.step) * args.step - 1.0) < 1e-9):
        parser.error("--step must divide 1 s (the cycles' sample interval), e.g. 0.1 or 0.01")

    from fmpy import extract, read_model_description

    try:
        md = read_model_description(str(fmu))
        cycles = [V.read_cycle(c) for c in (args.cycle or list(V.CYCLES))]
        start_values = V.parse_sets(md, args.set)
    except (V.UsageError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_ERROR
    args.out.mkdir(parents=True, exist_ok=True)
    judgements = []
    with tempfile.TemporaryDirectory() as tmp:
        unzipdir = extract(str(fmu), tmp)
        try:
            res = V.resolve(unzipdir, md, start_values)
        except Exception as e:  # the FMU refused a value, or cannot be loaded
            print(f"error: the FMU refused: {e}", file=sys.stderr)
            return EXIT_ERROR
        lim = res.limits
        print(f"{fmu}: {md.modelName} {md.guid}, closed loop at h = {args.step} s; limits "
              f"{lim.traction:.0f} N traction, {lim.brake:.0f} N brake, "
              f"{lim.power / 1e3:.1f} kW; Cr = {res.body.Cr}"
              + (" (--strict)" if args.strict else ""))
        print(V.TABLE_HEADER)
        for cycle in cycles:
            peaks = V.demand_peaks(cycle, res.body, res.theta)
            run = V.drive(unzipdir, md, cycle, args.step, body=res.body, limits=lim,
                          start_values=start_values, theta=res.theta)
            j = V.judge(peaks, run, lim, args.strict)
            judgements.append(j)
            print(V.table_row(j), flush=True)
            V.plot_cycle(V.demand(cycle, res.body, res.theta), run,
                         args.out / f"{cycle.name}.png", lim)
    print("\nVerdicts")
    for j in judgements:
        print(f"{j.cycle:<12} " + ("pass" if j.passed else "FAIL: " + "; ".join(j.reasons)))
        for f in j.findings:
            print(f"{'':<12}   limit_exceeded: {f['message']}")
    passed = all(j.passed for j in judgements)
    if args.json:
        doc = {"schema_version": 1, "pass": passed, "strict": args.strict,
               "fmu": {"path": str(fmu), "sha256": hashlib.sha256(fmu.read_bytes()).hexdigest(),
                       "platforms": _platforms(fmu)},
               "parameters": res.values, "set": start_values,
               "cycles": {j.cycle: V.judgement_json(j) for j in judgements}}
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"plots in {args.out}/")
    return EXIT_PASS if passed else EXIT_FAIL


if __name__ == "__main__":
    sys.exit(main())
