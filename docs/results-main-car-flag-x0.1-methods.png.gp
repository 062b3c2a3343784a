# cosil plot: redraw with  gnuplot results-main-car-flag-x0.1-methods.png.gp
set terminal pngcairo size 560,400 font "DejaVu Sans,10" noenhanced
set output "results-main-car-flag-x0.1-methods.png"
set grid
set key noenhanced font ",8"
set multiplot layout 1,1 title "Car-Flag at 10 % (16,080 steps, rho 1): every method, 4 seeds each"
set title "car-flag"
set xlabel "environment steps"
set ylabel "success rate"
set key below left horizontal maxcols 2
set yrange [-0.02:1.02]
unset logscale y
plot "results-main-car-flag-x0.1-methods.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#0072B2" title "adv-off (4 seeds)", \
     "results-main-car-flag-x0.1-methods.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#D55E00" title "bc+sac (4 seeds)", \
     "results-main-car-flag-x0.1-methods.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#009E73" title "bc2sac (4 seeds)", \
     "results-main-car-flag-x0.1-methods.png.dat" index 3 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#CC79A7" fs transparent solid 0.18 noborder notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb "#CC79A7" title "cosil (4 seeds)", \
     "results-main-car-flag-x0.1-methods.png.dat" index 4 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#E69F00" fs transparent solid 0.18 noborder notitle, \
     '' index 4 using 1:2 with lines lw 2 lc rgb "#E69F00" title "dagger (4 seeds)", \
     "results-main-car-flag-x0.1-methods.png.dat" index 5 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#56B4E9" fs transparent solid 0.18 noborder notitle, \
     '' index 5 using 1:2 with lines lw 2 lc rgb "#56B4E9" title "sac (4 seeds)", \
     "results-main-car-flag-x0.1-methods.png.dat" index 6 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#332288" fs transparent solid 0.18 noborder notitle, \
     '' index 6 using 1:2 with lines lw 2 lc rgb "#332288" title "sac, memory none (4 seeds)", \
     "results-main-car-flag-x0.1-methods.png.dat" index 7 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#999933" fs transparent solid 0.18 noborder notitle, \
     '' index 7 using 1:2 with lines lw 2 lc rgb "#999933" title "td3 (4 seeds)", \
     0.42 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     0.115 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
unset multiplot
