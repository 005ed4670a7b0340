# Queries per second from one `make bench` run, as a clustered bar chart
# (log scale): per level and query kind, bsphull beside Embree, Bullet
# (rayTest / convexSweepTest; for the world btDbvtBroadphase), Quake's
# SV_RecursiveHullCheck on qbsp's hulls (E1M1) and the uniform grid (the
# world). Input: the data file `make bench-chart` extracts from the bench's
# name=value lines; `-` marks a peer that has no such query.
# Usage: gnuplot -e "data='FILE'; out='PNG'" tests/bench/chart.gp
set terminal pngcairo size 1400,560 font ",10" noenhanced
set output out
set datafile missing '-'
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.85 border -1
set boxwidth 0.9
set logscale y
set yrange [0.001:100]
set ylabel "millions per second (one core); world: objects inserted and paired"
set grid ytics
set key top right
set xtics rotate by -35 scale 0
set title "bsphull beside Embree 3, Bullet 3, Quake's hull check and a uniform grid (one run, build/bench/bench.txt)"
plot data using 2:xtic(1) title "bsphull", \
     '' using 3 title "Embree rtcIntersect1", \
     '' using 4 title "Bullet rayTest / convexSweepTest / btDbvtBroadphase", \
     '' using 5 title "Quake SV_RecursiveHullCheck (qbsp hulls)", \
     '' using 6 title "uniform grid"
