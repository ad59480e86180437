#!/bin/sh
# Run the whole suite (`make test`) with CPU-bound busy loops beside it (default 2, one per core
# here), then stop them and print the result: the suite must pass on a busy machine.
#   tools/test_under_load.sh [N_LOOPS] [-- extra make arguments]
set -u
cd "$(dirname "$0")/.." || exit 1
loops=${1:-2}
[ $# -gt 0 ] && shift
[ "${1:-}" = "--" ] && shift
pids=""
i=0
while [ "$i" -lt "$loops" ]; do
    sh -c 'while :; do :; done' &
    pids="$pids $!"
    i=$((i + 1))
done
stop_loops() { for p in $pids; do kill "$p" 2>/dev/null; done; wait 2>/dev/null; }
trap 'stop_loops; exit 130' INT TERM
echo "test_under_load: $loops busy loops running (pids$pids); make test $*"
start=$(date +%s)
# started from a background shell, SIGINT may be ignored here and in every child, which would
# void the suite's signal tests: run make with SIGINT back at its default
python3 -c 'import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); os.execvp("make", sys.argv[1:])' \
    make test "$@"
rc=$?
stop_loops
trap - INT TERM
echo "test_under_load: make test with $loops busy loops: exit $rc after $(( $(date +%s) - start )) s"
exit $rc
