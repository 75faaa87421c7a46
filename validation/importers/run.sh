#!/usr/bin/env bash
# Runs every third-party importer that is installed on fmus/VehicleBody.fmu and
# fmus/fmi3/VehicleBody.fmu with its default options, skips the others with the reason, and
# prints the table of issue #23 (compare.py says what each cell means).
#
#   validation/importers/run.sh [FMI2_FMU [FMI3_FMU]]
#
# The FMUs default to $VEHICLE_BODY_FMU / $VEHICLE_BODY_FMU3, else the repo's fmus/ (made by
# `cargo run --release -- package`). fmpy is always run: with $IMPORTERS_PYTHON, else from
# validation/.venv when it is there (scripts/test makes it), else from a temporary venv with the
# FMPy and numpy of validation/requirements.txt.
# PyFMI and libcosimpy run when that Python imports them; the FMU Compliance Checker
# (`fmuCheck.linux64`) and fmusim when they are on PATH (or named by $FMUCHECK_LINUX64 and
# $FMUSIM; $FMUCHECK_VERSION names a checker built outside its Subversion tree, which calls
# itself "Test"); fmusim also with `--solver cvode`. validation/importers/build-tools.sh builds
# fmusim, the checker and PyFMI from their sources and prints these variables;
# validation/importers/RESULTS.md has the last measured table.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
fmu2="${1:-${VEHICLE_BODY_FMU:-$root/fmus/VehicleBody.fmu}}"
fmu3="${2:-${VEHICLE_BODY_FMU3:-$root/fmus/fmi3/VehicleBody.fmu}}"
for f in "$fmu2" "$fmu3"; do
  if [ ! -f "$f" ]; then
    echo "$f does not exist: run \`cargo run --release -- package\` first, or name the FMUs" >&2
    exit 2
  fi
done

python="${IMPORTERS_PYTHON:-$root/validation/.venv/bin/python}"
if [ ! -x "$python" ] || ! "$python" -c "import fmpy" 2>/dev/null; then
  venv="$(mktemp -d)/venv"
  trap 'rm -rf "$(dirname "$venv")"' EXIT
  python3 -m venv "$venv"
  fmpy_pin="$(grep -i '^fmpy==' "$root/validation/requirements.txt" || echo fmpy)"
  numpy_pin="$(grep -i '^numpy==' "$root/validation/requirements.txt" || echo numpy)"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "$fmpy_pin" "$numpy_pin"
  python="$venv/bin/python"
fi

echo "importers on $(date -u +%Y-%m-%d), commit $(git -C "$root" rev-parse --short HEAD 2>/dev/null || echo '?')"
echo "FMI 2: $fmu2"
echo "FMI 3: $fmu3"
echo
"$python" "$here/compare.py" "$fmu2" "$fmu3"
