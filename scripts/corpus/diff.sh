#!/usr/bin/env bash
# Compares two result directories of scripts/corpus/run.sh.
#
#   scripts/corpus/diff.sh BEFORE_DIR AFTER_DIR
#
# Prints a unified diff for every command whose record differs (and for
# index.txt), then a summary. Exit status: 0 when all records are identical,
# 1 when any differs or is missing on one side, 64 on bad usage.
set -u
export LC_ALL=C
if [ $# -ne 2 ] || [ ! -d "$1" ] || [ ! -d "$2" ]; then
    echo "usage: $0 BEFORE_DIR AFTER_DIR" >&2
    exit 64
fi
A=$1
B=$2
names=$( (cd "$A" && ls -1 [0-9][0-9][0-9].txt 2>/dev/null; cd "$B" && ls -1 [0-9][0-9][0-9].txt 2>/dev/null) | sort -u)
same=0
differ=0
missing=0
list=""
for f in $names; do
    id=${f%.txt}
    if [ ! -f "$A/$f" ] || [ ! -f "$B/$f" ]; then
        echo "=== $id: only in $([ -f "$A/$f" ] && echo "$A" || echo "$B")"
        missing=$((missing + 1))
        list="$list $id"
        continue
    fi
    if cmp -s "$A/$f" "$B/$f"; then
        same=$((same + 1))
    else
        echo "=== $id: $(sed -n 's/^command: //p' "$A/$f" | head -1)"
        diff -u --label "before/$f" --label "after/$f" "$A/$f" "$B/$f"
        differ=$((differ + 1))
        list="$list $id"
    fi
done
index_note=""
if ! cmp -s "$A/index.txt" "$B/index.txt"; then
    echo "=== index.txt"
    diff -u --label before/index.txt --label after/index.txt "$A/index.txt" "$B/index.txt"
    index_note=", index.txt differs"
fi
total=$((same + differ + missing))
echo "summary: $total commands: $same identical, $differ different, $missing missing on one side$index_note"
if [ "$differ" -gt 0 ] || [ "$missing" -gt 0 ] || [ -n "$index_note" ]; then
    echo "differing:$list"
    exit 1
fi
exit 0
