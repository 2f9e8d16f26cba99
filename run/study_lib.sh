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
  # one study at a time in a folder (each run's folder is removed before it
  # runs): the lock is held on fd 9 until the script and its runs have ended
  exec 9>>"$study/.study.lock"
  if ! flock -n 9; then
    echo "${0##*/}: another study is running in $study; wait for it to end" >&2
    exit 2
  fi
  rm -f "$study/.stopped" "$study/.failed"
  # a Ctrl-C (or a SIGTERM to the script) marks the study stopped instead of
  # ending the script at once: the runs, which got the Ctrl-C too (or get a
  # SIGTERM from stop_if_stopped), are waited for while they checkpoint
  trap 'touch "$study/.stopped"' INT TERM
}

# Ctrl-C reaches the runs, which stop themselves (psph checkpoints and exits
# 4), and the script, whose trap (study_start) only marks the study stopped;
# so does a run stopped by a signal of its own.  stop_if_stopped then stops
# the other run and ends the script, instead of letting it go on to the next
# run.  A run that fails (other than a blow-up,
# exit 3, which the study's document reports) is listed in $study/.failed,
# and fail_if_failed ends the script (after all its runs) before the
# document is rewritten.
STOP_GRACE=${STOP_GRACE:-10}  # seconds
study_run() {  # SLOT LABEL PSPH_ARGS...: one fresh run into $study/LABEL
  local slot=$1 label=$2 rc=0
  shift 2
  # This function runs as a job, in a subshell of its own, and a SIGTERM can
  # reach the subshell without psph (e.g. pkill -f run/compare_density, which
  # matches the subshells too): the subshell would die and leave psph to run
  # to its end, orphaned.  So the subshell passes it on to psph, which
  # checkpoints, and waits for it to end.  The trap is set before psph
  # starts: a SIGTERM before then stops the run before it starts, and one
  # that comes as psph starts, before $run is known, is passed on as soon as
  # it is (psph takes a repeat within 0.25 s as the same request).
  local run="" term=0 again
  trap 'term=1; [ -z "${run:-}" ] || kill -TERM "$run" 2>/dev/null || true' TERM
  # a fresh run: nothing of an earlier study's run of this label (its
  # checkpoints, or a result that a failure now would leave in place) stays
  rm -rf "${study:?}/$label"
  if [ "$term" -eq 1 ]; then
    touch "$study/.stopped"
    return 0
  fi
  NUMBA_CACHE_DIR="$numba_cache/shard$slot" "$py" -m psph "$@" --out "$study/$label" --quiet &
  run=$!
  [ "$term" -eq 0 ] || kill -TERM "$run" 2>/dev/null || true
  while :; do
    rc=0
    wait "$run" || rc=$?
    # a wait that the trapped signal interrupts returns > 128 while psph
    # runs on (an ended, unreaped psph still answers kill -0)
    kill -0 "$run" 2>/dev/null && continue
    # psph has ended; if it ended just as the trap ran, its status is not
    # yet reported and a second wait gives it (else 127: nothing to report)
    again=0
    wait "$run" 2>/dev/null || again=$?
    [ "$again" -eq 127 ] || rc=$again
    break
  done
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
  # A run still going: a Ctrl-C reached it too, and it is checkpointing
  # (a second, other signal now would abort it: psph/stop.py), so it gets
  # STOP_GRACE seconds to end; one the signal did not reach then gets a
  # SIGTERM of its own, sent to its job's subshell, which passes it on to
  # psph (study_run).
  local job waited=0
  while [ -n "$(jobs -rp)" ] && [ "$waited" -lt "$((2 * STOP_GRACE))" ]; do
    sleep 0.5
    waited=$((waited + 1))
  done
  for job in $(jobs -rp); do kill -TERM "$job" 2>/dev/null || true; done
  wait || true
  echo "${0##*/}: stopped by a signal (the runs' checkpoints are kept)" >&2
  exit 130
}

fail_if_failed() {
  [ -e "$study/.failed" ] || return 0
  echo "${0##*/}: runs failed: $(paste -sd ',' "$study/.failed" | sed 's/,/, /g'); the study's document is not rewritten" >&2
  exit 1
}
