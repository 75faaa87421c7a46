#!/usr/bin/env python3
"""Drive any build of the VehicleBody FMU through UDDS, HWFET and WLTC class 2 with fmpy.

    python validation/run_cycles.py FMU [--out DIR] [--step H]

For each cycle: the paper's force demand (computed in Python from the cycle: F = m a + F_roll +
F_aero), then a closed-loop run of the FMU (a feedforward + PI driver stepping FMU2Slave every H
seconds, forces limited to the measured 2500 N / 7460 N / 92.5 kW). Prints one table row per
cycle, writes DIR/<cycle>.png (speed: cycle vs FMU with the EPA band; force: demand and applied,
with the limits drawn), and exits with status 1 when a verdict fails: a demand or applied peak
beyond a limit, the FMU flagging limit_exceeded, or a point outside the EPA tolerance (+-2 mph
within +-1 s). --traction-limit, --brake-limit and --power-limit judge against other measured
limits. Needs only fmpy, numpy and matplotlib.
"""
import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import vehicle as V  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("fmu", type=Path, help="the FMU (e.g. fmus/VehicleBody.fmu)")
    parser.add_argument("--out", type=Path, default=Path("out/cycles"),
                        help="where to write the PNG plots (default: out/cycles)")
    parser.add_argument("--step", type=float, default=0.1,
                        help="communication step of the closed loop, s (default: 0.1)")
    parser.add_argument("--traction-limit", type=float, default=V.LIMITS.traction,
                        help="traction limit, N (default: the dynamometer's %(default)s)")
    parser.add_argument("--brake-limit", type=float, default=V.LIMITS.brake,
                        help="brake limit, N (default: the brake tester's %(default)s)")
    parser.add_argument("--power-limit", type=float, default=V.LIMITS.power,
                        help="traction power limit, W (default: %(default)s, 124 hp)")
    args = parser.parse_args(argv)
    limits = V.Limits(args.traction_limit, args.brake_limit, args.power_limit)
    if not args.fmu.is_file():
        parser.error(f"{args.fmu} is not a file")
    if not (args.step > 0 and abs(round(1.0 / args.step) * args.step - 1.0) < 1e-9):
        parser.error("--step must divide 1 s (the cycles' sample interval), e.g. 0.1 or 0.01")

    from fmpy import extract, read_model_description

    md = read_model_description(str(args.fmu))
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"{args.fmu}: {md.modelName} {md.version or ''} {md.guid}, closed loop at "
          f"h = {args.step} s; limits {limits.traction:.0f} N traction, "
          f"{limits.brake:.0f} N brake, {limits.power / 1e3:.1f} kW")
    print(V.TABLE_HEADER)
    failed = []
    with tempfile.TemporaryDirectory() as tmp:
        unzipdir = extract(str(args.fmu), tmp)
        for name in V.CYCLES:
            cycle = V.read_cycle(name)
            d = V.demand(cycle)
            run = V.drive(unzipdir, md, cycle, args.step, limits=limits)
            result = V.verdict(d, run, limits)
            print(V.table_row(result), flush=True)
            V.plot_cycle(d, run, args.out / f"{name}.png", limits)
            if not result.passed:
                failed.append((name, result.failures))
    for name, why in failed:
        print(f"FAIL {name}: " + "; ".join(why))
    print(f"plots in {args.out}/")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
