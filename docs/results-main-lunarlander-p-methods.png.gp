# cosil plot: redraw with  gnuplot results-main-lunarlander-p-methods.png.gp
set terminal pngcairo size 560,372 font "DejaVu Sans,10" noenhanced
set output "results-main-lunarlander-p-methods.png"
set grid
set key noenhanced font ",8"
set multiplot layout 1,1 title "LunarLander-P, full budget (rho 0.2): 4 methods, 4 seeds each"
set title "lunarlander-p"
set xlabel "environment steps"
set ylabel "return"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-main-lunarlander-p-methods.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#0072B2" title "adv-off (4 seeds)", \
     "results-main-lunarlander-p-methods.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#D55E00" title "cosil (4 seeds)", \
     "results-main-lunarlander-p-methods.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#009E73" title "dagger (4 seeds)", \
     "results-main-lunarlander-p-methods.png.dat" index 3 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#CC79A7" fs transparent solid 0.18 noborder notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb "#CC79A7" title "sac (4 seeds)", \
     156.955956 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     -203.444431 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
unset multiplot
