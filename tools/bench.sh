#!/usr/bin/env bash
# Prints the SPAM core benchmark table (neighbour search, operator assembly) on 1 and 2 ranks;
# the operator applies against the STREAM triad are timed by -study bench without -bench_products 0
# (docs/performance.md), whose triad arrays would count in the memory column.
# Usage: tools/bench.sh [path/to/spamguv] [N list]   e.g. tools/bench.sh build/spamguv 10000,100000,1000000
set -euo pipefail
exe="${1:-build/spamguv}"
list="${2:-10000,100000,1000000}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB"
for np in 1 2; do
  mpiexec -n "$np" "$exe" -study bench -bench_n "$list" -bench_repeat 3 -bench_products 0
done
