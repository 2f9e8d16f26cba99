# Shared by run/compare_density and run/floating_body_study (sourced, not run).
#   study_start DEFAULT_STUDY_DIR "$@"   then   study_run SLOT LABEL PSPH_ARGS...
#   (SLOT 0 or 1: which of the two runs side by side), then stop_if_stopped and
#   fail_if_failed before the document is written.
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
  # numba's cache is not safe for two processes compiling into it at once
  # (numba issue #4807; README, Numba's cache): the two runs side by side use
  # run/test's two shard caches, which run/setup clears when psph changes
  numba_cache="${NUMBA_CACHE_DIR:-$here/.venv/numba-cache}"
  mkdir -p "$study"
  rm -f "$study/.stopped" "$study/.failed"
}

# Ctrl-C reaches the runs, which stop themselves (psph checkpoints and exits
# 4), not the script (bash leaves it to a child that handles it): a run
# stopped so leaves a mark, and stop_if_stopped ends the script instead of
# letting it go on to the next run.  A run that fails (other than a blow-up,
# exit 3, which the study's document reports) is listed in $study/.failed,
# and fail_if_failed ends the script before the document is rewritten.
study_run() {  # SLOT LABEL PSPH_ARGS...: one fresh run into $study/LABEL
  local slot=$1 label=$2 rc=0
  shift 2
  # a fresh run: nothing of an earlier study's run of this label (its
  # checkpoints, or a result that a failure now would leave in place) stays
  rm -rf "${study:?}/$label"
  NUMBA_CACHE_DIR="$numba_cache/shard$slot" "$py" -m psph "$@" --out "$study/$label" --quiet || rc=$?
  case $rc in
    0) ;;
    3) echo "run $label blew up (the document reports it)" >&2 ;;
    4) touch "$study/.stopped" ;;
    *) echo "$label (exit $rc)" >> "$study/.failed"
       echo "run $label failed (exit $rc)" >&2 ;;
  esac
}

stop_if_stopped() {
  [ -e "$study/.stopped" ] || return 0
  # a run still going in the background (a signal reached only the other):
  # psph itself must get the SIGTERM, to checkpoint and stop; its parent is
  # the job's subshell
  local job
  for job in $(jobs -p); do pkill -TERM -P "$job" 2>/dev/null || true; done
  wait || true
  echo "${0##*/}: stopped by a signal (the runs' checkpoints are kept)" >&2
  exit 130
}

fail_if_failed() {
  [ -e "$study/.failed" ] || return 0
  echo "${0##*/}: runs failed: $(paste -sd ',' "$study/.failed" | sed 's/,/, /g'); the study's document is not rewritten" >&2
  exit 1
}
