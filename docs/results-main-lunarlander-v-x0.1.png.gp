# cosil plot: redraw with  gnuplot results-main-lunarlander-v-x0.1.png.gp
set terminal pngcairo size 560,372 font "DejaVu Sans,10" noenhanced
set output "results-main-lunarlander-v-x0.1.png"
set grid
set key noenhanced font ",8"
set multiplot layout 1,1 title "LunarLander-V, 8,080 steps (10 % of the paper's), 4 seeds, 4 of 8 methods so far"
set title "lunarlander-v"
set xlabel "environment steps"
set ylabel "return"
set key below left horizontal maxcols 2
set autoscale y
plot "results-main-lunarlander-v-x0.1.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#0072B2" title "cosil (4 seeds)", \
     "results-main-lunarlander-v-x0.1.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#D55E00" title "dagger (4 seeds)", \
     "results-main-lunarlander-v-x0.1.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#009E73" title "sac (4 seeds)", \
     "results-main-lunarlander-v-x0.1.png.dat" index 3 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#CC79A7" fs transparent solid 0.18 noborder notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb "#CC79A7" title "td3 (4 seeds)", \
     156.956023 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     -203.444735 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
unset multiplot
