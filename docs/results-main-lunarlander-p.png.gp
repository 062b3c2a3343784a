# cosil plot: redraw with  gnuplot results-main-lunarlander-p.png.gp
set terminal pngcairo size 1120,372 font "DejaVu Sans,10" noenhanced
set output "results-main-lunarlander-p.png"
set grid
set key noenhanced font ",8"
set multiplot layout 1,2 title "LunarLander-P at the paper's full budget (80,800 steps, rho 0.2): COSIL, ADV-Off, recurrent SAC, 4 seeds"
set title "lunarlander-p"
set xlabel "environment steps"
set ylabel "return"
set key below left horizontal maxcols 2
set autoscale y
unset logscale y
plot "results-main-lunarlander-p.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#0072B2" title "adv-off (4 seeds)", \
     "results-main-lunarlander-p.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#D55E00" title "cosil (4 seeds)", \
     "results-main-lunarlander-p.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#009E73" title "sac (4 seeds)", \
     156.955956 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     -203.444431 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
set title "lunarlander-p"
set xlabel "environment steps"
set ylabel "alpha"
set key below left horizontal maxcols 2
set autoscale y
set logscale y
plot "results-main-lunarlander-p.png.dat" index 3 using 1:($2-$3 > $2/10 ? $2-$3 : $2/10):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb "#0072B2" title "adv-off (4 seeds)", \
     "results-main-lunarlander-p.png.dat" index 4 using 1:($2-$3 > $2/10 ? $2-$3 : $2/10):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 4 using 1:2 with lines lw 2 lc rgb "#D55E00" title "cosil (4 seeds)", \
     "results-main-lunarlander-p.png.dat" index 5 using 1:($2-$3 > $2/10 ? $2-$3 : $2/10):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 5 using 1:2 with lines lw 2 lc rgb "#009E73" title "sac (4 seeds)"
unset multiplot
