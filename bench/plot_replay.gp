# Every tick of a recorded run (scripts/bench.sh, vmnav-bench-replay --csv):
#   gnuplot -e "csv='...'; png='...'; name='exp1'" bench/plot_replay.gp
# The median of each tick's repetitions along the run, the set changes marked, the tracked
# points of the interest set on the right axis.
set terminal pngcairo size 900,500 noenhanced
set output png
set datafile separator ","
set title sprintf("vmnav-bench-replay: every tick of %s (median of the repetitions)", name)
set xlabel "tick"
set ylabel "tick cost [us]"
set y2label "tracked points of the interest set"
set ytics nomirror
set y2tics
set yrange [0:110<*]  # autoscaled, never below the 100 us line
set y2range [0:*]
set grid
set key top right
set arrow from graph 0, first 100 to graph 1, first 100 nohead dt 2 lc rgb "red"
set label "100 us: 10 % of a 1 kHz period (issue 8)" at graph 0.01, first 103 tc rgb "red"
plot csv skip 1 using 1:2 with lines lc rgb "#1f77b4" title "tick cost (median)", \
     csv skip 1 using 1:($7 > 0 ? $2 : 1/0) with points pt 7 ps 0.8 lc rgb "red" title "set changes", \
     csv skip 1 using 1:8 axes x1y2 with lines lc rgb "#999999" title "tracked points"
