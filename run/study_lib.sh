# Shared by run/compare_density and run/floating_body_study (sourced, not run).
#   study_start DEFAULT_STUDY_DIR "$@"   then   study_run LABEL PSPH_ARGS...
# study_start checks the arguments ([STUDY_DIR]; a relative one is the
# caller's path, resolved before the cd to the checkout), sets up, and sets
# $here, $py and $study.

study_start() {
  local default=$1
  shift
  here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
  if [ $# -gt 1 ] || [[ "${1:-}" == -* ]]; then
    echo "usage: run/${0##*/} [STUDY_DIR]   (default STUDY_DIR: $default of the checkout)" >&2
    exit 2
  fi
  study=$(realpath -m -- "${1:-$here/$default}")
  cd "$here"
  bash run/setup >/dev/null
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 HDF5_USE_FILE_LOCKING=FALSE
  py="$here/.venv/bin/python"
  mkdir -p "$study"
  rm -f "$study/.stopped"
}

# Ctrl-C reaches the runs, which stop themselves (psph checkpoints and exits
# 4), not the script (bash leaves it to a child that handles it): a run
# stopped so leaves a mark, and stop_if_stopped ends the script instead of
# letting it go on to the next run.
study_run() {  # LABEL PSPH_ARGS...: one fresh run into $study/LABEL
  local label=$1 rc=0
  shift
  rm -rf "$study/$label/checkpoints"  # of an interrupted earlier study: this is a fresh run
  "$py" -m psph "$@" --out "$study/$label" --quiet || rc=$?
  case $rc in
    0) ;;
    4) touch "$study/.stopped" ;;
    *) echo "run $label failed" >&2 ;;
  esac
}

stop_if_stopped() {
  [ -e "$study/.stopped" ] || return 0
  kill $(jobs -p) 2>/dev/null || true
  wait || true
  echo "${0##*/}: stopped by a signal (the runs' checkpoints are kept)" >&2
  exit 130
}
