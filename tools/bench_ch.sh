#!/usr/bin/env bash
# Prints the Cahn-Hilliard benchmark table: the scene smooth-static-ch with its default implicit
# solver on 1 and 2 ranks, then (with an N list) the same model at growing N on the unannealed
# lattice with the quadric curvature estimator (exact on the sphere at every N), and PFHub 1(d)
# (the cotangent Laplacian) at the same N with sigma scaled as 1/sqrt(N).
# Usage: tools/bench_ch.sh [path/to/spamguv] [N list] [end time for the N series, us] [rank list, default 1,2]
#   [end time of the PFHub 1(d) series, default 1000 us] [N list of that series, default the N list]
#   e.g. tools/bench_ch.sh build/spamguv 4000,16000,64000 700 1
#   BENCH_SCENE=0 tools/bench_ch.sh build/spamguv "" 20 1,2 1000 2562,10242,40962,163842   # PFHub 1(d) series only
#   BENCH_CSV_DIR=DIR keeps each row's monitor CSV there (per-decade counts: tools/check_solver_bound.py)
#   BENCH_FACTORED=1 adds a row with the factored CH preconditioner to each PFHub 1(d) row (whose
#   scene uses the Hessian one); the PFHub 1(d) end time may go up to 1e6 (the span is extended)
#   BENCH_SPINODAL="N list" adds spinodal growth on the cotangent Laplacian with the Hessian
#   preconditioner (smooth-static-ch, jittered raw lattice, quadric H, sigma = 0.063167
#   sqrt(1e6 / N)) to BENCH_SPINODAL_T us (default 20); BENCH_SPINODAL_ILU="N list" adds a row
#   with options/parts/ch-hessian-ilu.opts at those N
set -euo pipefail
exe="${1:-build/spamguv}"
list="${2:-}"
tn="${3:-20}"
nps="${4:-1,2}"
tp="${5:-1000}"
plist="${6:-$list}"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB; load $(cut -d' ' -f1 /proc/loadavg)"
row() { # ranks N T label options... (the scene is smooth-static-ch unless the options give one)
  local np="$1" n="$2" t="$3" label="$4"; shift 4
  local out="$tmp/run.log"
  local mon=()
  if [ -n "${BENCH_CSV_DIR:-}" ]; then # the monitor CSV of each row, for tools/check_solver_bound.py
    mkdir -p "$BENCH_CSV_DIR"
    mon=(-mon_file "$BENCH_CSV_DIR/$(tr -c 'A-Za-z0-9\n' _ <<<"$label" | tr -s _)_np${np}_N${n}.csv")
  fi
  /usr/bin/time -f "%e %M" -o "$tmp/time" mpiexec -n "$np" "$exe" -scene smooth-static-ch -ts_max_time "$t" -mon_progress 0 "$@" "${mon[@]}" > "$out" 2>&1
  local line steps rej newton krylov tswall wall mem
  line="$(grep 'reached t' "$out")"
  steps="$(sed -E 's/.* in ([0-9]+) steps.*/\1/' <<<"$line")"
  rej="$(sed -E 's/.* ([0-9]+) rejected.*/\1/' <<<"$line")"
  newton="$(sed -E 's/.* ([0-9]+) Newton.*/\1/' <<<"$line")"
  krylov="$(sed -E 's/.* ([0-9]+) Krylov.*/\1/' <<<"$line")"
  tswall="$(sed -E 's/.* ([0-9.]+) s wall.*/\1/' <<<"$line")"
  read -r wall mem < "$tmp/time"
  awk -v l="$label" -v np="$np" -v n="$n" -v t="$t" -v s="$steps" -v r="$rej" -v nw="$newton" -v k="$krylov" -v tw="$tswall" -v w="$wall" -v m="$mem" \
    'BEGIN { printf "| %s | %d | %d | %g | %d | %d | %d | %d | %.1f | %.1f | %.1f | %.3f | %.0f |\n", l, np, n, t, s, r, nw, k, (nw ? k / nw : 0), tw, w, tw / s, m / 1024 }'
}
echo "| solver | ranks | N | T [us] | steps | rejected | Newton | Krylov | Krylov/Newton | TS wall [s] | total wall [s] | s/step | peak mem/rank [MiB] |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
# BENCH_SCENE=0 leaves out the N = 3990 rows (for the N series alone)
[ "${BENCH_SCENE:-1}" = 0 ] || for np in ${nps//,/ }; do
  row "$np" 3990 700 "scene default (seed operator: local roots, ILU(2) and ILU(0), SELL products)"
  row "$np" 3990 700 "CSR products (-comp_lap_format aij)" -comp_lap_format aij
  row "$np" 3990 700 "exact mixed solve (-comp_ch_pc mixed)" -comp_ch_pc mixed
done
if [ -n "$list" ]; then
  for n in ${list//,/ }; do
    sigma="$(awk -v n="$n" 'BEGIN { printf "%.6f", sqrt(2 * 4 * 3.141592653589793 * 12.6^2 / n) }')"
    for np in ${nps//,/ }; do
      row "$np" "$n" "$tn" "scene default, raw lattice, quadric H" -geom_n "$n" -spam_sigma "$sigma" -geom_surface raw -curv_estimator quadric
    done
  done
fi
span=0,1,5,10,20,50,100,200,500,1000,2000,5000,10000,20000,50000,100000,200000,500000,1000000
if [ -n "$plist" ]; then
  for n in ${plist//,/ }; do
    sigma="$(awk -v n="$n" 'BEGIN { printf "%.6f", 1.25 * sqrt(163842 / n) }')"
    for np in ${nps//,/ }; do
      row "$np" "$n" "$tp" "pfhub1d (scene default: Hessian preconditioner)" -scene pfhub1d -geom_n "$n" -spam_sigma "$sigma" -ts_time_span "$span"
      [ "${BENCH_FACTORED:-0}" = 0 ] || row "$np" "$n" "$tp" "pfhub1d, -comp_ch_pc factored" -scene pfhub1d -geom_n "$n" -spam_sigma "$sigma" -ts_time_span "$span" -comp_ch_pc factored
    done
  done
fi
if [ -n "${BENCH_SPINODAL:-}" ]; then
  ilu_opts="$(dirname "$0")/../options/parts/ch-hessian-ilu.opts"
  for n in ${BENCH_SPINODAL//,/ }; do
    sigma="$(awk -v n="$n" 'BEGIN { printf "%.6f", 0.063167 * sqrt(1e6 / n) }')"
    spin=(-geom_n "$n" -spam_sigma "$sigma" -geom_surface raw -geom_jitter 0.5 -curv_estimator quadric
      -spam_laplacian cotangent -comp_ch_pc hessian -ts_dt 1e-9 -comp_dt_min 1e-13)
    for np in ${nps//,/ }; do
      row "$np" "$n" "${BENCH_SPINODAL_T:-20}" "spinodal, cotangent, Hessian preconditioner (default: hierarchy)" "${spin[@]}"
      if [[ ",${BENCH_SPINODAL_ILU:-}," == *",$n,"* ]]; then
        row "$np" "$n" "${BENCH_SPINODAL_T:-20}" "spinodal, cotangent, Hessian preconditioner, ch-hessian-ilu.opts" "${spin[@]}" -options_file "$ilu_opts"
      fi
    done
  done
fi
