# Queries per second on E1M1 from one `make bench` run, as a clustered bar
# chart (log scale). Input: the data file `make bench-chart` extracts from
# the bench's name=value lines; `-` marks a peer that has no such query.
# Usage: gnuplot -e "data='FILE'; out='PNG'" tests/bench/chart.gp
set terminal pngcairo size 960,480 font ",10" noenhanced
set output out
set datafile missing '-'
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.85 border -1
set boxwidth 0.9
set logscale y
set yrange [0.001:100]
set ylabel "million queries per second (one core)"
set grid ytics
set key top right
set title "E1M1: bsphull beside its recursive forms, Embree 3 and Bullet 3 (one run of make bench)"
plot data using 2:xtic(1) title "bsphull", \
     '' using 3 title "recursive (FAQ 1.23 / 1.27)", \
     '' using 4 title "Quake-style recursive hull check", \
     '' using 5 title "Embree rtcIntersect1", \
     '' using 6 title "Bullet rayTest / convexSweepTest"
