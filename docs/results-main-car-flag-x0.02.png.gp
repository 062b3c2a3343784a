# cosil plot: redraw with  gnuplot results-main-car-flag-x0.02.png.gp
set terminal pngcairo size 560,400 font "DejaVu Sans,10" noenhanced
set output "results-main-car-flag-x0.02.png"
set grid
set key noenhanced font ",8"
set multiplot layout 1,1
set title "car-flag"
set xlabel "environment steps"
set ylabel "success rate"
set key below left horizontal maxcols 2
set yrange [-0.02:1.02]
plot "results-main-car-flag-x0.02.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#1f77b4" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#1f77b4" title "adv-off (4 seeds)", \
     "results-main-car-flag-x0.02.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#d62728" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#d62728" title "bc+sac (4 seeds)", \
     "results-main-car-flag-x0.02.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#2ca02c" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#2ca02c" title "bc2sac (4 seeds)", \
     "results-main-car-flag-x0.02.png.dat" index 3 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#ff7f0e" fs transparent solid 0.18 noborder notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb "#ff7f0e" title "cosil (4 seeds)", \
     "results-main-car-flag-x0.02.png.dat" index 4 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#9467bd" fs transparent solid 0.18 noborder notitle, \
     '' index 4 using 1:2 with lines lw 2 lc rgb "#9467bd" title "dagger (4 seeds)", \
     "results-main-car-flag-x0.02.png.dat" index 5 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#8c564b" fs transparent solid 0.18 noborder notitle, \
     '' index 5 using 1:2 with lines lw 2 lc rgb "#8c564b" title "sac (4 seeds)", \
     "results-main-car-flag-x0.02.png.dat" index 6 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#e377c2" fs transparent solid 0.18 noborder notitle, \
     '' index 6 using 1:2 with lines lw 2 lc rgb "#e377c2" title "sac, memory none (4 seeds)", \
     "results-main-car-flag-x0.02.png.dat" index 7 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#17becf" fs transparent solid 0.18 noborder notitle, \
     '' index 7 using 1:2 with lines lw 2 lc rgb "#17becf" title "td3 (4 seeds)", \
     0.42 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     0.115 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
unset multiplot
