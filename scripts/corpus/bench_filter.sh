#!/usr/bin/env bash
# Filters the stdout of `subdiv bench` down to what does not depend on timing:
# per row the workload, backend, output points, sampled error, check verdict
# and sample counts (the first three and the last three columns). The timing
# columns (median/setup/kernel/up-dn ms, Mpts/s, GB/s, memset/memcpy/dev
# fill/plan fill ratios) are dropped. Rows that report an error are kept whole.
set -u
awk '
NR == 1 && $1 == "id" { print "id backend out_points err check samples(e/s/p/i)"; next }
/ error: / { print; next }
NF >= 6 { print $1, $2, $3, $(NF-2), $(NF-1), $NF; next }
{ print }
'
