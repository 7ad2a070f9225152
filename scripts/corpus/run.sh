#!/usr/bin/env bash
# Runs every command of scripts/corpus/commands.txt with one subdiv binary and
# records what it did, normalised, into RESULT_DIR/NNN.txt (+ index.txt).
#
#   scripts/corpus/run.sh BINARY RESULT_DIR
#
# Each command runs with `bash -o pipefail -c`, cwd = the repository root, in a
# fresh empty $OUT, under a timeout (CORPUS_TIMEOUT seconds, default 120).
# A nonzero exit status is recorded as data, never treated as a failure of
# this script. See scripts/corpus/README.md for what is normalised and why.
set -u

if [ $# -ne 2 ]; then
    echo "usage: $0 BINARY RESULT_DIR" >&2
    exit 64
fi

export LC_ALL=C
CORPUS_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$CORPUS_DIR/../.." && pwd)
BIN_ARG=$1
RESULTS=$2
TIMEOUT=${CORPUS_TIMEOUT:-120}

case $BIN_ARG in
    /*) BIN=$BIN_ARG ;;
    *) BIN=$(pwd)/$BIN_ARG ;;
esac
if [ ! -x "$BIN" ] || [ -d "$BIN" ]; then
    echo "$0: $BIN_ARG is not an executable file" >&2
    exit 64
fi

mkdir -p "$RESULTS" || exit 1
RESULTS=$(cd "$RESULTS" && pwd)
rm -f "$RESULTS"/[0-9][0-9][0-9].txt "$RESULTS/index.txt" "$RESULTS/timings.log"

WORK=$(mktemp -d "${TMPDIR:-/tmp}/subdiv-corpus.XXXXXXXX") || exit 1
cleanup() { rm -rf -- "$WORK"; }
trap cleanup EXIT
trap 'cleanup; exit 130' INT
trap 'cleanup; exit 143' TERM

# The binary is invoked through a link named `subdiv`: clap names the program
# after argv[0] in usage lines, so /tmp/subdiv-before and target/debug/subdiv
# must both read as `subdiv`.
mkdir -p "$WORK/bin"
ln -s "$BIN" "$WORK/bin/subdiv"

# A stable environment: no backend override, a fixed help width.
unset SUBDIV_BACKEND LINES
export COLUMNS=100
export SUBDIV="$WORK/bin/subdiv"
export IN=scripts/corpus/inputs
export CORPUS=scripts/corpus
OUTDIR="$WORK/out"

# sed -E script that removes what is volatile between two runs of one binary.
# Paths first (longest first), then temporary names, then durations.
sed_escape() { printf '%s' "$1" | sed -e 's/[][\/.*^$|+?(){}]/\\&/g'; }
NORM=$(mktemp "$WORK/norm.XXXXXX.sed")
{
    printf 's/%s/$OUT/g\n' "$(sed_escape "$OUTDIR")"
    printf 's/%s/$SUBDIV/g\n' "$(sed_escape "$SUBDIV")"
    printf 's/%s/$WORK/g\n' "$(sed_escape "$WORK")"
    printf 's/%s/$ROOT/g\n' "$(sed_escape "$ROOT")"
    printf 's/%s/$BINARY/g\n' "$(sed_escape "$BIN")"
    # temporaries and backups of the output transactions
    echo 's/(\.subdiv-(tmp|bak))-[A-Za-z0-9]{6}/\1-XXXXXX/g'
    # durations: "12.3 ms", "45µs", "0.82 s", "1m 3s"
    echo 's/[0-9]+(\.[0-9]+)?( )?(ns|µs|us|ms)\b/<DUR>/g'
    echo 's/\b[0-9]+\.[0-9]+( )?s\b/<DUR>/g'
} >"$NORM"

normalise() { sed -E -f "$NORM"; }

# the commands: non-blank lines that do not start with #
mapfile -t COMMANDS < <(grep -v -E '^[[:space:]]*(#|$)' "$CORPUS_DIR/commands.txt")

cd "$ROOT" || exit 1
total_start=$(date +%s.%N)
n=0
for cmd in "${COMMANDS[@]}"; do
    n=$((n + 1))
    id=$(printf '%03d' "$n")
    rm -rf -- "$OUTDIR"
    mkdir -p "$OUTDIR"
    export OUT="$OUTDIR"
    t0=$(date +%s.%N)
    timeout --kill-after=10 "$TIMEOUT" bash -o pipefail -c "$cmd" \
        </dev/null >"$WORK/stdout" 2>"$WORK/stderr"
    rc=$?
    t1=$(date +%s.%N)
    {
        echo "# $id"
        echo "command: $cmd"
        echo "exit: $rc"
        echo "--- stdout"
        normalise <"$WORK/stdout"
        echo "--- stderr"
        normalise <"$WORK/stderr"
        echo "--- files under \$OUT (sha256, bytes, path)"
        (cd "$OUTDIR" && find . -mindepth 1 -type f -printf '%P\n' | sort |
            while IFS= read -r f; do
                printf '%s  %s  %s\n' "$(sha256sum <"$f" | cut -d' ' -f1)" \
                    "$(stat -c %s -- "$f")" "$f"
            done)
        echo "--- directories under \$OUT"
        (cd "$OUTDIR" && find . -mindepth 1 -type d -printf '%P/\n' | sort)
        echo "--- other entries under \$OUT"
        (cd "$OUTDIR" && find . -mindepth 1 ! -type f ! -type d -printf '%P (%y)\n' | sort)
    } >"$RESULTS/$id.txt"
    printf '%s exit=%s %s\n' "$id" "$rc" "$cmd" >>"$RESULTS/index.txt"
    printf '%s %6.2f s  %s\n' "$id" "$(echo "$t1 - $t0" | bc)" "$cmd" >>"$RESULTS/timings.log"
    printf '%s exit=%-3s %6.2f s\n' "$id" "$rc" "$(echo "$t1 - $t0" | bc)" >&2
done
total_end=$(date +%s.%N)
printf 'total %.1f s for %d commands\n' "$(echo "$total_end - $total_start" | bc)" "$n" \
    | tee -a "$RESULTS/timings.log" >&2
