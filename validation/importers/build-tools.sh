#!/usr/bin/env bash
# Builds the third-party importers that run.sh runs besides fmpy, from their sources, without
# network access beyond the package registries (Debian and PyPI): fmusim (Reference-FMUs), the
# FMU Compliance Checker (with the FMI Library 2.0.3 it pins), and PyFMI (with FMI Library 3 and
# Assimulo). Nothing of theirs is kept in this repository: the sources come from local git
# mirrors, the builds go to OUT.
#
#   validation/importers/build-tools.sh [TOOL...]      TOOL: fmusim fmucheck fmil3 venv assimulo pyfmi
#                                                      (default: all, in that order)
#
# Parameters (environment):
#   MIRROR   directory of bare git repositories named OWNER+NAME/repo     (/work/.mirror)
#   OUT      where the sources are unpacked and the tools built            (/tmp/build-importers)
#   PYTHON   the Python the venv for PyFMI is made from                    (python3; 3.11 used)
#   JOBS     parallel make jobs                                            (2)
#   REFERENCE_FMUS_REV  Reference-FMUs revision with fmusim: v0.0.39 (c8d4e6d), the last tag
#                       that has it (fmusim was removed in 7b3fc08, before v0.0.40)
#   FMUCHECK_REV        FMUComplianceChecker revision                      (HEAD: c704b98)
#   FMIL3_REV           fmi-library revision for PyFMI: 3.0.4, what PyFMI's Dockerfile uses
#   ASSIMULO_REV        Assimulo revision                                  (HEAD: a08af61)
#   PYFMI_REV           PyFMI revision                                     (HEAD: b704ebd)
#
# Needs, as root: apt-get install -y cmake gcc g++ gfortran libxml2-dev zlib1g-dev \
#   libminizip-dev libsundials-dev liblapack-dev libblas-dev
# (Debian 12: SUNDIALS 6.4.1, which fmusim's CVode code, written for 7.x, builds against with
# SUN_COMM_NULL defined as NULL; Assimulo supports 6.x.)
#
# At the end it prints the environment run.sh needs to find the tools.
set -euo pipefail
MIRROR="${MIRROR:-/work/.mirror}"
OUT="${OUT:-/tmp/build-importers}"
PYTHON="${PYTHON:-python3}"
JOBS="${JOBS:-2}"
REFERENCE_FMUS_REV="${REFERENCE_FMUS_REV:-v0.0.39}"
FMUCHECK_REV="${FMUCHECK_REV:-HEAD}"
FMIL3_REV="${FMIL3_REV:-3.0.4}"
ASSIMULO_REV="${ASSIMULO_REV:-HEAD}"
PYFMI_REV="${PYFMI_REV:-HEAD}"

repo() {
  local d="$MIRROR/$1/repo"
  [ -d "$d" ] || { echo "no mirror of $1 at $d (fetch it first)" >&2; exit 2; }
  echo "$d"
}

# unpack OWNER+NAME REV DEST [PATH...]: the tree at REV, without its .git.
unpack() {
  local r; r="$(repo "$1")"
  rm -rf "$3"; mkdir -p "$3"
  git --git-dir="$r" archive "$2" "${@:4}" | tar -x -C "$3"
  echo "$1 $2 = $(git --git-dir="$r" rev-parse --short "$2^{commit}")" >> "$OUT/REVISIONS"
}

fmusim() {
  # fmusim's CMake downloads and builds zlib, libxml2 and CVode; Debian's are used instead, so
  # it is compiled directly from its source list (fmusim/CMakeLists.txt).
  local d="$OUT/fmusim"
  unpack modelica+Reference-FMUs "$REFERENCE_FMUS_REV" "$d" fmusim include src
  (cd "$d/fmusim" && gcc -O2 -o fmusim ./*.c ../src/FMI.c ../src/FMI1.c ../src/FMI2.c \
      ../src/FMI3.c ../src/structured_variable_name.yy.c ../src/structured_variable_name.tab.c \
      -I. -I../include -I/usr/include/libxml2 -I/usr/include/minizip \
      "-DFMUSIM_VERSION=\"${REFERENCE_FMUS_REV#v}\"" -DSUN_COMM_NULL=NULL \
      -lxml2 -lminizip -lz -lsundials_cvode -lsundials_nvecserial -lsundials_sunmatrixdense \
      -lsundials_sunlinsoldense -ldl -lm)
  "$d/fmusim/fmusim" --version
}

fmucheck() {
  # Its CMake clones FMI Library (GIT_TAG 2.0.3) from GitHub: pointed at the mirror. FMIL's
  # own tests (FMILIB_BUILD_TESTS, ON in the checker's settings) are not built.
  local d="$OUT/fmucheck"
  unpack modelica-tools+FMUComplianceChecker "$FMUCHECK_REV" "$d/src"
  sed -i -e "s|GIT_REPOSITORY \"https://github.com/modelon-community/fmi-library.git\"|GIT_REPOSITORY \"$(repo modelon-community+fmi-library)\"|" \
    -e 's|-DFMILIB_BUILD_TESTS:BOOLEAN=ON|-DFMILIB_BUILD_TESTS:BOOLEAN=OFF|' "$d/src/CMakeLists.txt"
  grep -q "GIT_REPOSITORY \"$MIRROR" "$d/src/CMakeLists.txt"
  mkdir -p "$d/build"
  (cd "$d/build" && cmake -DFMUCHK_INSTALL_PREFIX="$d/install" -DCMAKE_BUILD_TYPE=Release ../src \
    && make -j"$JOBS" install)
  echo "FMIL for the checker: $(git -C "$d/src/FMIL" describe --tags)" >> "$OUT/REVISIONS"
  "$d/install/fmuCheck.linux64" 2>&1 | head -1 || true
}

fmil3() {
  # FMI Library 3 for PyFMI; its zlib, minizip and expat are bundled in its tree (ThirdParty/).
  local d="$OUT/fmil3"
  unpack modelon-community+fmi-library "$FMIL3_REV" "$d/src"
  cmake -S "$d/src" -B "$d/build" -DCMAKE_INSTALL_PREFIX="$d/install" -DFMILIB_BUILD_TESTS=OFF \
    -DCMAKE_BUILD_TYPE=Release
  make -C "$d/build" -j"$JOBS" install
}

venv() {
  # PyFMI's and Assimulo's build and run requirements (their setup.cfg), and fmpy so that one
  # Python runs every importer.
  "$PYTHON" -m venv "$OUT/venv"
  local root; root="$(cd "$(dirname "$0")/../.." && pwd)"
  "$OUT/venv/bin/pip" install --quiet "cython>=3.0.7" numpy scipy matplotlib setuptools wheel \
    "$(grep -i '^fmpy==' "$root/validation/requirements.txt" || echo fmpy)"
}

assimulo() {
  # As PyFMI's Dockerfile builds it (setup.cfg removed: its setup_requires would be fetched).
  local d="$OUT/assimulo"
  unpack modelon-community+Assimulo "$ASSIMULO_REV" "$d"
  rm "$d/setup.cfg"
  (cd "$d" && "$OUT/venv/bin/python" setup.py install --sundials-home=/usr \
    --blas-home=/usr/lib/x86_64-linux-gnu/ --lapack-home=/usr/lib/x86_64-linux-gnu/)
}

pyfmi() {
  local d="$OUT/pyfmi"
  unpack modelon-community+PyFMI "$PYFMI_REV" "$d"
  (cd "$d" && "$OUT/venv/bin/python" setup.py install --fmil-home="$OUT/fmil3/install")
  (cd /tmp && "$OUT/venv/bin/python" -c 'import pyfmi, assimulo; print("PyFMI", pyfmi.__version__)')
}

mkdir -p "$OUT"
tools=("$@")
[ ${#tools[@]} -gt 0 ] || tools=(fmusim fmucheck fmil3 venv assimulo pyfmi)
for t in "${tools[@]}"; do
  case "$t" in
    fmusim | fmucheck | fmil3 | venv | assimulo | pyfmi) echo "== $t"; "$t" ;;
    *) echo "unknown tool $t" >&2; exit 2 ;;
  esac
done

echo
echo "revisions built (also in $OUT/REVISIONS):"
cat "$OUT/REVISIONS"
echo
echo "for validation/importers/run.sh:"
echo "  export FMUSIM=$OUT/fmusim/fmusim/fmusim"
echo "  export FMUCHECK_LINUX64=$OUT/fmucheck/install/fmuCheck.linux64"
echo "  export FMUCHECK_VERSION=\"$(git --git-dir="$(repo modelica-tools+FMUComplianceChecker)" rev-parse --short "$FMUCHECK_REV") (FMIL 2.0.3)\""
echo "  export IMPORTERS_PYTHON=$OUT/venv/bin/python"
