# Tick cost against the number of points (scripts/bench.sh): gnuplot -e "dat='...'; png='...'" bench/plot.gp
set terminal pngcairo size 900,600 noenhanced
set output png
set title "vmnav-bench: cost per call against the number of points (same run)"
set xlabel "points in the interest set"
set ylabel "CPU time per call [us]"
set logscale xy
set xtics (4, 16, 64)
set grid
set key top left Left reverse
set arrow from 3.5,100 to 70,100 nohead dt 2 lc rgb "red"
set label "10 % of a 1 kHz period" at 4.2,115 tc rgb "red"
plot dat using 1:2 with linespoints lw 2 title "navigator step, ours (RANSAC on)", \
     dat using 1:3 with linespoints lw 2 title "navigator step, ours (RANSAC off)", \
     dat using 1:4 with linespoints lw 2 title "navigator step, ViSP", \
     dat using 1:5 with linespoints lw 2 title "final servo, ours", \
     dat using 1:6 with linespoints lw 2 title "final servo, ViSP vpServo", \
     dat using 1:7 with points pt 7 ps 1.5 title "steady tick call by call, ours: p99.9", \
     dat using 1:8 with points pt 9 ps 1.5 title "first tick after load (two fresh sets): p99.9"
