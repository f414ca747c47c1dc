#!/bin/bash
# Interleaved: 4 dem binaries, 2 threads on 20,000 and 180,000, and 1 thread on 20,000.
cd /work/main
B=../shared/bench/packed_20000.txt
out=/tmp/ab4.csv
echo "round,binary,particles,threads,wall_s,checksum" > $out
for r in 1 2 3 4 5; do
 for bin in dem_old dem_new dem_new2 dem_new3; do
  for sc in "1 800 20000 2" "3 90 180000 2" "1 800 20000 1"; do
   set -- $sc
   [ "$4" = 1 ] && [ "$bin" != dem_old ] && [ "$bin" != dem_new3 ] && continue
   /tmp/$bin --threads $4 bench --from $B --steps $2 --warmup 50 --replicate $1,$1 | python3 -c "import json,sys; d=json.load(sys.stdin); print('$r,$bin,$3,$4,%s,%s'%(d['wall_s'],d['state_checksum']))" >> $out
  done
 done
done
