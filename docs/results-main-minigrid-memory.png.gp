# cosil plot: redraw with  gnuplot results-main-minigrid-memory.png.gp
set terminal pngcairo size 1680,358 font "DejaVu Sans,10" noenhanced
set output "results-main-minigrid-memory.png"
set grid
set key noenhanced font ",8"
set multiplot layout 1,3 title "Minigrid-Memory at the paper's full budget (100,500 steps, rho 1): COSIL, seeds 0-1"
set title "minigrid-memory"
set xlabel "environment steps"
set ylabel "success rate"
set key below left horizontal maxcols 2
set yrange [-0.02:1.02]
unset logscale y
plot "results-main-minigrid-memory.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (2 seeds)", \
     1 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     0.16 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
set title "minigrid-memory"
set xlabel "environment steps"
set ylabel "divergence D (COSIL)"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-main-minigrid-memory.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (2 seeds)"
set title "minigrid-memory"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-main-minigrid-memory.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (2 seeds)"
unset multiplot
