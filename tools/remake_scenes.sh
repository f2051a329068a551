#!/bin/sh
# Remakes the scenes' data in docs/data and their pictures in docs/figures (docs/scenes.md):
# every static and dented scene at its defaults to 700 us, with the monitor CSV, the summary
# and, for the static scenes and smooth-dent-ch (with and without the probes), an HDF5 series for
# the pictures (in run/, not kept in docs).
#   tools/remake_scenes.sh                 # every scene
#   tools/remake_scenes.sh smooth-static-lg smooth-dent-lg   # only these (the rest is kept)
# Run from the source directory after the build; about 20 minutes on 2 cores.
set -e
exe=${SPAMGUV:-build/spamguv}
py=/usr/bin/python3
static="smooth-static-ch smooth-static-lg rough-static-ch rough-static-lg"
dent="smooth-dent-ch smooth-dent-lg smooth-dent-ch-l4 smooth-dent-lg-l4"
scenes=${*:-$static $dent}
mkdir -p run
for s in $scenes; do
  case " $static " in
    *" $s "*)
      echo "== $s"
      $exe -scene $s -mon_progress 0 -mon_file docs/data/$s.csv -out_file run/$s.h5 -out_overwrite \
          -out_interval 1 > docs/data/$s.txt ;;
    *)
      echo "== $s (with and without the probes)"
      out= out0=  # the series of Fig 3 (the output never changes the steps: the CSVs are the same)
      [ $s = smooth-dent-ch ] && out="-out_file run/$s.h5 -out_overwrite" out0="-out_file run/$s-probe0.h5 -out_overwrite"
      $exe -scene $s -mon_progress 0 -mon_file docs/data/$s.csv -couple_file docs/data/$s-membrane.csv \
          $out > docs/data/$s.txt
      $exe -scene $s -probe 0 -mon_progress 0 -mon_file docs/data/$s-probe0.csv $out0 > docs/data/$s-probe0.txt ;;
  esac
done
tools/scene_summary.py docs/data/smooth-static-ch.csv docs/data/smooth-static-lg.csv docs/data/rough-static-ch.csv \
    docs/data/rough-static-lg.csv
for s in smooth-dent-ch smooth-dent-lg smooth-dent-ch-l4 smooth-dent-lg-l4; do
  tools/scene_summary.py docs/data/$s.csv docs/data/$s-probe0.csv
done
# pictures of the static scenes that were run now (their series are in run/)
for s in smooth-static-ch rough-static-ch; do
  [ -f run/$s.h5 ] && case " $scenes " in *" $s "*) $py tools/render.py run/$s.h5 -o docs/figures ;; esac
done
for s in smooth-static-lg rough-static-lg; do
  [ -f run/$s.h5 ] && case " $scenes " in *" $s "*) $py tools/render.py run/$s.h5 -o docs/figures --pictures phi ;; esac
done
$py tools/render.py docs/data/smooth-static-ch.csv docs/data/smooth-static-lg.csv docs/data/rough-static-ch.csv \
    docs/data/rough-static-lg.csv -o docs/figures --name static-energy --ylim=-320,320
# Fig 3: undented (static scene, and the dented scene's -probe 0 run) and dented phi at 700 us,
# H < -0.27 1/um marked; Figs 2b and 2c: the dented scenes' free energies, with the undented pair
case " $scenes " in *" smooth-static-ch "*|*" smooth-dent-ch "*)
  [ -f run/smooth-static-ch.h5 ] && [ -f run/smooth-dent-ch.h5 ] && [ -f run/smooth-dent-ch-probe0.h5 ] &&
      $py tools/render.py --fig3 run/smooth-static-ch.h5 run/smooth-dent-ch-probe0.h5 run/smooth-dent-ch.h5 \
          -o docs/figures --name fig3-dent ;;
esac
$py tools/render.py docs/data/smooth-dent-ch.csv docs/data/smooth-dent-lg.csv docs/data/smooth-dent-ch-l4.csv \
    docs/data/smooth-dent-lg-l4.csv docs/data/smooth-dent-ch-probe0.csv docs/data/smooth-dent-lg-probe0.csv \
    -o docs/figures --name dent-energy --labels "dented, Lambda* = 8, CH (Fig 2b);dented, Lambda* = 8, LG (Fig 2b);\
dented, Lambda* = 4, CH (Fig 2c);dented, Lambda* = 4, LG (Fig 2c);undented (-probe 0), Lambda* = 8, CH;\
undented (-probe 0), Lambda* = 8, LG"
