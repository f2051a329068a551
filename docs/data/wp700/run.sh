#!/bin/bash
B=${1:-build/spamguv}
c="-scene smooth-static-ch -ts_max_time 700 -mon_progress 0"
t(){ n=$1; shift; /usr/bin/time -f "$n wall %e s" $B $c -mon_file $n.csv -phi_final_view hdf5:$n.h5 "$@" > $n.log 2>&1; tail -1 $n.log >> times.txt; }
t bdf
t bdf4 -ts_rtol 1e-4 -ts_atol 1e-4
t rk3bs -ts_type rk -ts_rk_type 3bs -ts_adapt_type basic -ts_rtol 1e-3 -ts_atol 1e-3 -mon_every 1000
t ref -ts_rtol 1e-7 -ts_atol 1e-7 -mon_every 100
t seed -ts_type euler -ts_adapt_type none -ts_dt 1e-4 -mon_every 100000
